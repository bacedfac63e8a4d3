"""The adaptive mode's switching rule on constructed estimates (plugins/feedback_modes)."""

from __future__ import annotations

import pytest
from hrtml_plugins.feedback_modes.adaptive import AdaptiveMode

from hrtml_core.framework.capability import Estimates, HumanCapability, LLMCapability
from hrtml_core.framework.feedback import ModeView
from hrtml_core.kitchen import load_layout

T = 0.5
EASY, MEDIUM, HARD = 0.21, 0.33, 0.73  # task_complexity of the built-in layouts


@pytest.mark.parametrize("task,human,llm,level", [
    (T, 0.3, 0.8, "superactive"),    # C_h < T, C_l strong: the robot closes the gap
    (T, 0.3, 0.55, "superactive"),   # C_h < T, C_l weak but working: out of their depth
    (T, 0.3, 0.3, "inactive"),       # C_h < T, C_l failing: its advice would mislead
    (T, 0.55, 0.55, "inactive"),     # C_h > T, C_l weak: the human leads
    (T, 0.55, 0.8, "superactive"),   # C_h > T, C_l strong: right instructions save decisions
    (EASY, 0.4, 0.58, "inactive"),   # an easy kitchen, a slow robot: inactive
    (MEDIUM, 0.55, 0.58, "inactive"),  # past the first seconds: a capable person leads
    (HARD, 0.55, 0.58, "superactive"),
    (HARD, 0.55, 0.4, "inactive"),   # ...unless the robot is clearly failing
    (EASY, 0.4, 0.85, "superactive"),  # a strong robot instructs on any kitchen by default
])
def test_the_rule_on_constructed_estimates(task, human, llm, level):
    assert AdaptiveMode().target(task, human, llm) == level


@pytest.mark.parametrize("task,human,llm,level", [
    (EASY, 0.4, 0.85, "passive"),    # a plain kitchen, a capable person: a strong robot's
                                     # instructions save them nothing (they weigh each one);
                                     # it still answers what they ask
    (EASY, 0.15, 0.85, "superactive"),  # ...but they close the gap of one out of their depth
    (MEDIUM, 0.55, 0.85, "superactive"),  # a mixed recipe: a strong robot instructs everyone
])
def test_instruct_above_keeps_a_strong_robot_quiet_on_a_plain_kitchen(task, human, llm, level):
    assert AdaptiveMode(instruct_above=0.3).target(task, human, llm) == level


def test_a_newcomer_to_a_demanding_kitchen_is_coached_first():
    # within coach_seconds of a kitchen with a mixed recipe (T above coach_above)
    coach = {"coach_seconds": 10.0}
    assert AdaptiveMode(**coach).target(MEDIUM, 0.55, 0.58, seconds=5) == "superactive"
    assert AdaptiveMode(**coach).target(MEDIUM, 0.55, 0.58, seconds=12) == "inactive"
    assert AdaptiveMode(**coach).target(EASY, 0.55, 0.58, seconds=5) == "inactive"  # plain
    assert AdaptiveMode(**coach).target(MEDIUM, 0.55, 0.4, seconds=5) == "inactive"  # failing
    assert AdaptiveMode().target(MEDIUM, 0.55, 0.58, seconds=0) == "inactive"  # off by default


def test_coaching_ends_with_a_switch_once_the_newcomer_has_had_it():
    mode = AdaptiveMode(coach_seconds=10.0)
    medium = {"task": MEDIUM, "human": 0.5, "llm": 0.58, "interruption": 0.3, "calls": 1.0}
    switches = [s for v in views(medium, range(120)) if (s := mode.observe(v))]
    assert [(s.from_mode, s.to_mode) for s in switches] == [("adaptive", "superactive"),
                                                            ("superactive", "inactive")]
    assert switches[1].reason["tick"] == 40 + 8  # coached 10 s, then held for 2 s


def test_strong_must_also_clear_the_task():
    hard = 0.85  # a kitchen harder than `strong`: the LLM must be above T itself
    mode = AdaptiveMode(failing=0.9)  # (out of their depth counts only with a working LLM)
    assert mode.target(hard, 0.9, 0.8) == "inactive"
    assert AdaptiveMode(failing=0.9).target(hard, 0.9, 0.9) == "superactive"


def test_costly_talk_steps_the_level_down():
    assert AdaptiveMode().target(T, 0.3, 0.8, interruption=0.95) == "active"
    assert AdaptiveMode().target(EASY, 0.4, 0.55, interruption=0.95) == "inactive"


def test_auto_start_takes_the_level_of_the_first_estimates():
    slow = {"task": EASY, "human": 0.5, "llm": 0.58, "interruption": 0.3, "calls": 1.0}
    fast = {**slow, "llm": 0.725}
    hard = {**slow, "task": HARD}
    for stats, level in ((slow, "inactive"), (fast, "superactive"), (hard, "superactive")):
        mode = AdaptiveMode(instruct_above=0.0)  # a strong LLM instructs on any kitchen
        first = mode.observe(views(stats, range(1))[0])
        assert first is not None and (first.from_mode, first.to_mode) == ("adaptive", level)


def test_the_start_waits_for_the_first_calls_record():
    mode = AdaptiveMode(instruct_above=0.0)
    none_yet = {"task": EASY, "human": 0.5, "llm": 0.7, "interruption": 0.3, "calls": 0.0}
    assert mode.observe(views(none_yet, range(1))[0]) is None
    first = mode.observe(views({**none_yet, "llm": 0.725, "calls": 1.0}, range(1, 2))[0])
    assert first is not None and first.to_mode == "superactive"


def test_hysteresis_needs_more_than_the_margin_to_flip_back():
    mode = AdaptiveMode(margin=0.05, strong=0.7, instruct_above=0.0)
    assert mode.target(EASY, 0.5, 0.8) == "superactive"
    assert mode.target(EASY, 0.5, 0.67) == "superactive"  # below strong, not by the margin
    assert mode.target(EASY, 0.5, 0.64) == "inactive"
    assert mode.target(EASY, 0.5, 0.74) == "inactive"  # back above, not by the margin
    assert mode.target(EASY, 0.5, 0.76) == "superactive"


def views(stats: dict[str, float], ticks: range) -> list[ModeView]:
    return [ModeView(tick=t, tick_seconds=0.25, ticks_total=240, stats=stats) for t in ticks]


def test_observe_starts_waits_for_evidence_then_switches_once_it_holds():
    mode = AdaptiveMode(start="passive", warmup_seconds=6, settle_seconds=2, dwell_seconds=10)
    weak = {"task": T, "human": 0.2, "llm": 0.9, "interruption": 0.1}
    switches = [s for v in views(weak, range(60)) if (s := mode.observe(v))]
    assert [(s.from_mode, s.to_mode) for s in switches] == [("adaptive", "passive"),
                                                            ("passive", "superactive")]
    assert switches[1].reason["tick"] == 24 + 8  # 6 s warm-up, then held for 2 s
    assert mode.current() == "superactive" and mode.shows_instruction(
        ModeView(tick=61, tick_seconds=0.25, ticks_total=240, new_human_assignment=True))
    # the dwell: an estimate swinging back at once does not switch again within 10 s
    wrong = {**weak, "llm": 0.3}
    later = [s for v in views(wrong, range(60, 70)) if (s := mode.observe(v))]
    assert later == []
    after = [s for v in views(wrong, range(70, 90)) if (s := mode.observe(v))]
    assert [(s.from_mode, s.to_mode) for s in after] == [("superactive", "inactive")]


def test_inactive_closes_the_chat():
    mode = AdaptiveMode(start="inactive")
    mode.observe(views({"task": T, "human": 0.5, "llm": 0.5}, range(1))[0])
    assert mode.current() == "inactive" and not mode.human_can_chat()
    with pytest.raises(ValueError):
        AdaptiveMode(start="loud")


def test_the_estimates_come_from_what_the_robot_observes():
    est = Estimates.for_layout(load_layout("hard"))
    assert est.task == pytest.approx(0.73)
    human, llm = HumanCapability(), LLMCapability()
    start_h, start_l = human.value, llm.value
    for _ in range(20):
        human.tick(had_subtask=True, stood_still=True)
        llm.call(fallback=True, latency_ms=5000, tick_seconds=0.25, attempts=3)
        llm.advised(False)
    assert human.value < start_h and llm.value < start_l


def test_the_quiet_level_is_the_one_given():
    """Where the rule gives no instructions the human leads: with the chat closed
    (`inactive`) or open for them (`passive`); a step down from superactive is unchanged."""
    assert AdaptiveMode(quiet="passive").target(T, 0.55, 0.55) == "passive"
    assert AdaptiveMode(quiet="inactive").target(T, 0.55, 0.55) == "inactive"
    assert AdaptiveMode(quiet="passive").target(T, 0.3, 0.8) == "superactive"
    assert AdaptiveMode(quiet="passive").target(T, 0.3, 0.8, interruption=0.95) == "active"
    with pytest.raises(ValueError, match="quiet"):
        AdaptiveMode(quiet="superactive")
