"""Exact pairing: every mode of a participant on one layout meets the same person.

The sim learns across a participant's trials; `plan_trials` gives every mode of a
layout the experience of the participant's first trial there (`TrialSpec.experience`),
so a paired difference between modes is the modes' effect, not the trial order's."""

from __future__ import annotations

from functools import partial

from hrtml_plugins.feedback_modes.adaptive import AdaptiveMode
from hrtml_plugins.humans.person import SimHuman

from hrtml_core import evaluation as ev
from hrtml_core.evaluation import calibrate as cal
from hrtml_core.evaluation.population import load_population
from hrtml_core.hookspecs import hookimpl
from hrtml_core.plugins import get_plugin_manager

LAYOUTS = ("easy", "medium", "hard")


class StayInactive:
    """An adaptive mode that starts inactive and never gets to decide."""

    @hookimpl
    def register_feedback_modes(self, register):
        register("adaptive-stays", partial(AdaptiveMode, start="inactive",
                                          warmup_seconds=1e9))


def test_every_mode_of_a_layout_gets_the_experience_of_its_first_trial():
    pm = get_plugin_manager(load_entry_points=False)
    people = ev.participants(3, "sim", seed=4, pm=pm)
    plan = ev.plan_trials(list(LAYOUTS), ["inactive", "passive", "superactive"], people,
                          seed=4, seconds=5)
    for person in people:
        mine = [s for s in plan if s.participant == person.id]
        for layout in LAYOUTS:
            here = [s for s in mine if s.layout == layout]
            assert {s.experience for s in here} == {min(s.order for s in here)}
        assert len({s.order for s in mine}) == 9  # the order itself is still shuffled


def test_an_adaptive_that_never_leaves_inactive_ties_inactive_per_participant():
    pm = get_plugin_manager(load_entry_points=False)
    pm.register(StayInactive(), name="stay-inactive")
    population = load_population(SimHuman.population_file)
    scores = cal.simulate(population, pm=pm, seed=3, participants=5, seconds=60,
                          layouts=LAYOUTS, modes=("inactive", "adaptive-stays"))
    for layout in LAYOUTS:
        assert scores[(layout, "adaptive-stays")] == scores[(layout, "inactive")], layout
    assert len({s for layout in LAYOUTS for s in scores[(layout, "inactive")]}) > 1
