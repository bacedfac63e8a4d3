"""The `degraded` backend: latency charged on the virtual clock, error rates, its --llm form."""

from __future__ import annotations

import pytest
from helpers import built_in_pm, start_situation
from hrtml_plugins.humans import GreedyHuman
from hrtml_plugins.llm_backends.degraded import DegradedBackend, parse_spec
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.errors import HrtmlError
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen import load_layout
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import RequestKind
from hrtml_core.reasoning.select import choose, resolve_backend


def test_the_llm_form_parses_and_bad_parameters_are_one_line_errors(pm):
    backend = resolve_backend("degraded:rules?latency=1.5&misread=0.1", pm)
    assert isinstance(backend, DegradedBackend)
    assert backend.params.latency == 1.5 and backend.params.misread == 0.1
    assert backend.params.bad_advice == 0.2  # the documented default
    assert choose("degraded", pm).name == "degraded"
    assert parse_spec(None)[0] == "rules" and parse_spec("?seed=3")[1].seed == 3
    for bad, word in (("rules?latncy=1", "latncy"), ("rules?misread=2", "misread"),
                      ("rules?latency=1&latency=2", "twice"), ("degraded:rules", "itself")):
        with pytest.raises(HrtmlError, match=word):
            parse_spec(bad)


def test_latency_is_charged_on_the_virtual_clock_without_waiting(pm):
    lay = load_layout("easy")

    def robot_waits_for_its_second_subtask(llm: str) -> tuple[int, float]:
        """Ticks the robot has no subtask between its first and its second (the first is
        asked before the clock starts; asking ahead is off, so the wait is the call's)."""
        session = Session(SessionConfig(layout="easy", mode="inactive", backend=llm,
                                        seconds=20, ask_ahead=False),
                          GreedyHuman(lay, lay.seats.human, 0), pm=built_in_pm())
        calls = []
        session.manager.record = lambda r: (calls.append(r), session._note_call(r))
        session.start()  # a slow backend's first assignment; rules answer on tick 0
        if session.manager.assigned_to("robot") is None:
            session.tick()
        first, waited = session.manager.assigned_to("robot"), 0
        assert first is not None
        for _ in range(80):
            session.tick()
            now = session.manager.assigned_to("robot")
            if now is None:
                waited += 1
            elif now != first:
                break
        return waited, max(c.latency_ms for c in calls)

    fast, fast_ms = robot_waits_for_its_second_subtask("rules")
    slow, slow_ms = robot_waits_for_its_second_subtask(
        "degraded:rules?latency=2&spread=0&wrong_assign=0")
    assert fast <= 2 and slow >= 8  # 2 s of thinking at 0.25-s ticks
    assert slow_ms >= 2000 > fast_ms


def test_error_rates_grow_with_task_complexity():
    d = DegradedBackend("rules?capability=0.5")
    easy, hard = load_layout("easy"), load_layout("hard")
    assert d.rate(0.2, easy) < 0.2 < d.rate(0.2, hard) <= 0.4
    assert d.rate(0.0, hard) == 0


@pytest.mark.parametrize("kind", [RequestKind.ASSIGN, RequestKind.CLASSIFY])
def test_errors_are_injected_and_counted(kind):
    situation = start_situation("hard")
    if kind == RequestKind.CLASSIFY:
        from dataclasses import replace

        situation = replace(situation, message="I'll do the serving")
    rules = Reasoner(RulesBackend())
    always = Reasoner(DegradedBackend("rules?latency=0&misread=1&wrong_assign=1"),
                      fallback=RulesBackend())
    never = Reasoner(DegradedBackend("rules?latency=0&misread=0&wrong_assign=0"),
                     fallback=RulesBackend())
    right = rules.call(kind, situation).answer
    assert never.call(kind, situation).answer == right
    wrong = [always.call(kind, situation) for _ in range(5)]
    assert any(w.answer != right or w.record.fallback for w in wrong)
    assert sum(always.backend.injected.values()) >= 5


def test_each_request_kind_has_its_own_random_stream():
    """Common random numbers: the n-th assignment is as late and as wrong whatever else
    was asked before it (a mode that suggests more does not shift the robot's luck)."""
    from hrtml_core.reasoning.requests import Request

    situation = start_situation("medium")

    def assignments(extra_suggestions: int) -> list[tuple[float, str]]:
        d = DegradedBackend("rules?wrong_assign=0.5&bad_advice=0.5&seed=4")
        out = []
        for _ in range(6):
            for _ in range(extra_suggestions):
                d.complete(Request(RequestKind.SUGGEST, None, situation))
            done = d.complete(Request(RequestKind.ASSIGN, None, situation))
            out.append((round(done.virtual_seconds, 6), done.answer.model_dump_json()))
        return out

    assert assignments(0) == assignments(3)
    other_seed = DegradedBackend("rules?seed=5").complete(
        Request(RequestKind.ASSIGN, None, situation)).virtual_seconds
    assert other_seed != assignments(0)[0][0]


def test_each_participant_gets_their_own_robot_luck():
    from hrtml_core.evaluation.crn import seeded_backend

    assert seeded_backend("degraded:rules", 7) == "degraded:rules?seed=7"
    assert seeded_backend("degraded:rules?latency=1", 7) == "degraded:rules?latency=1&seed=7"
    assert seeded_backend("degraded", 7) == "degraded:?seed=7"
    assert seeded_backend("degraded:rules?seed=1", 7) == "degraded:rules?seed=1"  # explicit
    assert seeded_backend("rules", 7) == "rules"
    assert parse_spec(seeded_backend("degraded", 7).split(":", 1)[1])[1].seed == 7
