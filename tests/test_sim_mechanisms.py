"""The mechanisms that separate the feedback modes, one by one, and the time-use counts.

Checking and re-planning (a capable person gains little from an instruction and pays
to drop their own plan), overload (a message mid-step makes a person out of their depth
lose their step), habit (the next step of a role comes without deliberation), and the
tick accounting that `bench/mode_effects.py` reads from the store.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

from helpers import start_view
from hrtml_plugins.humans import SimHuman
from hrtml_plugins.humans.person import DECIDE_SECONDS
from hrtml_plugins.humans.time_use import TICK_KINDS

from hrtml_core.framework.humans import RobotMessage
from hrtml_core.reasoning.instructions import instruction

ROOT = Path(__file__).resolve().parents[1]
QUIET = {"pace": 0.25, "initiative": 0.0, "asking": 0.0, "reading": 0.0}
EXPERT = {**QUIET, "knowledge": 1.0, "skill": 1.0, "trust": 1.0}




def words_for(lay, view, sid: int) -> str:
    """The Manager's sentence for step `sid`, from the human's cell."""
    return instruction(view.graph.get(sid), lay, view.state.chefs[view.chef].cell, view.costs)


def follow(sim: SimHuman, view, text: str) -> int:
    """Hear and take in an instruction; the ticks of thinking it cost them."""
    sim.hear(RobotMessage(view.tick, "instruction", text))
    before = sim.busy
    sim._take_in_instruction(replace(view, instruction=text))
    return sim.busy - before


def test_a_capable_person_weighs_an_instruction_a_lost_one_takes_it_as_it_is():
    lay, view = start_view("easy")
    expert = SimHuman(lay, lay.seats.human, 0, EXPERT)
    own = expert._own_next(view)
    assert own is not None
    cost = follow(expert, view, words_for(lay, view, own))
    assert expert.followed == 1 and expert.current == own
    assert cost == round(DECIDE_SECONDS / expert.tick_s)  # as long as deciding alone
    unchecked = SimHuman(lay, lay.seats.human, 0, {**EXPERT, "checking": 0.0})
    assert follow(unchecked, view, words_for(lay, view, own)) == 0
    # On hard, a person without the skill (gap near 1) has no view of their own to weigh.
    hard, hview = start_view("hard")
    novice = SimHuman(hard, hard.seats.human, 0, {**EXPERT, "skill": 0.0})
    step = next(s for s in hview.graph.ready())
    assert follow(novice, hview, words_for(hard, hview, step.id)) == 0
    assert novice.current == step.id


def test_an_instruction_that_names_another_step_costs_a_re_plan():
    lay, view = start_view("hard")  # onions and tomatoes: two different first steps
    expert = SimHuman(lay, lay.seats.human, 0, {**EXPERT, "checking": 0.0, "replan": 2.0})
    own = expert._own_next(view)
    other = next(s.id for s in view.graph.ready() if s.id != own
                 and words_for(lay, view, s.id) != words_for(lay, view, own))
    cost = follow(expert, view, words_for(lay, view, other))
    assert expert.use.advice["contradicted"] == 1 and expert.current == other
    assert cost == round(2.0 / expert.tick_s) and expert._replan_left == cost
    agreeing = SimHuman(lay, lay.seats.human, 0, {**EXPERT, "checking": 0.0, "replan": 2.0})
    assert follow(agreeing, view, words_for(lay, view, own)) == 0
    assert agreeing.use.advice["contradicted"] == 0
    # The re-planning ticks are counted as such, after the reading.
    still = expert.busy
    ticks = [expert.act(replace(view, tick=t)) for t in range(still)]
    assert ticks == ["stay"] * still and expert.use.ticks["replanning"] == cost
    assert expert.use.ticks["reading"] == still - cost > 0


def test_overload_loses_the_step_only_mid_step_and_out_of_ones_depth():
    hard, view = start_view("hard")

    def lost(params: dict, on_step: bool, messages: int = 40) -> int:
        sim = SimHuman(hard, hard.seats.human, 3, {**QUIET, "knowledge": 1.0, **params})
        for i in range(messages):
            sim.current = 1 if on_step else None
            sim.hear(RobotMessage(i, "reply", "Okay."))
        return sim.use.advice["lost_track"]

    assert lost({"skill": 0.0, "overload": 1.0}, on_step=True) == 40  # gap 1: every time
    assert 0 < lost({"skill": 0.3, "overload": 1.0}, on_step=True) < 40
    assert lost({"skill": 0.0, "overload": 1.0}, on_step=False) == 0  # nothing to lose
    assert lost({"skill": 0.0, "overload": 0.0}, on_step=True) == 0
    assert lost({"skill": 1.0, "overload": 1.0}, on_step=True) == 0  # within their depth
    # An instruction heard while losing track is missed: not followed, no trust lost.
    sim = SimHuman(hard, hard.seats.human, 0, {**QUIET, "skill": 0.0, "overload": 1.0,
                                               "trust": 1.0})
    sim.current = 1
    step = next(s for s in view.graph.ready())
    text = words_for(hard, view, step.id)
    sim.hear(RobotMessage(0, "instruction", text))
    sim.act(replace(view, instruction=text))
    assert sim.use.advice["missed"] == 1 and sim.followed == 0 and sim.trust.bad == 0


def test_the_next_step_of_a_role_takes_less_thought():
    lay, view = start_view("easy")
    step = next(s for s in view.graph.ready())
    step.preferred = "human"  # they said they would do it

    def thinking(habit: float) -> int:
        sim = SimHuman(lay, lay.seats.human, 0, {**EXPERT, "habit": habit})
        assert sim.choose(view) == step.id and sim.use.advice["routine"] == 1
        return sim.busy

    assert thinking(0.0) == 0
    assert thinking(1.0) == round(DECIDE_SECONDS / lay.trial.tick_seconds)


def test_every_tick_is_counted_once_and_stored_with_the_trial(tmp_path):
    db = tmp_path / "eval.db"
    run = subprocess.run([sys.executable, "-m", "hrtml_core.cli", "eval", "--layouts", "easy",
                          "--modes", "inactive,superactive", "--participants", "2",
                          "--seconds", "15", "--workers", "1", "-q", "--db", str(db)],
                         check=False, capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    import sqlite3

    con = sqlite3.connect(db)
    rows = con.execute("SELECT t.id, t.ticks_done, m.name, m.value FROM trials t JOIN "
                       "trial_metrics m ON m.trial_id = t.id WHERE m.name LIKE 'human:tick_%'"
                       ).fetchall()
    con.close()
    per_trial: dict[int, tuple[int, int]] = {}
    for tid, ticks, _name, value in rows:
        done, total = per_trial.get(tid, (ticks, 0))
        per_trial[tid] = (done, total + int(value))
    assert len(per_trial) == 4
    assert {name[len("human:tick_"):] for *_, name, _ in rows} == set(TICK_KINDS)
    assert all(done == total for done, total in per_trial.values())
    view = subprocess.run([sys.executable, "bench/mode_effects.py", str(db)],
                          check=False, capture_output=True, text=True, cwd=ROOT)
    assert view.returncode == 0, view.stderr
    lines = [line for line in view.stdout.splitlines() if line.startswith("| easy |")]
    assert len(lines) == 4  # two modes, in both tables
    missing = subprocess.run([sys.executable, "bench/mode_effects.py", str(tmp_path / "no.db")],
                             check=False, capture_output=True, text=True, cwd=ROOT)
    assert missing.returncode == 2 and missing.stderr.startswith("error:")
