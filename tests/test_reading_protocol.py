"""The reading time evaluation stores comes from the human-model protocol, not a guess
at attribute names (`ReadingHuman`)."""

from __future__ import annotations

from hrtml_plugins.humans.person import SimHuman

from hrtml_core.evaluation import reading_ticks_of
from hrtml_core.framework.humans import ReadingHuman, ScriptedHuman
from hrtml_core.kitchen.layout_files import load_layout


def test_a_model_that_counts_reading_ticks_reports_them_and_others_report_none():
    layout = load_layout("easy")
    sim = SimHuman(layout, layout.seats.human, 0, None)
    assert isinstance(sim, ReadingHuman)
    sim.lost_ticks = 7
    assert reading_ticks_of(sim) == 7
    scripted = ScriptedHuman()
    assert not isinstance(scripted, ReadingHuman) and reading_ticks_of(scripted) == 0
