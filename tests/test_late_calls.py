"""Every call a trial sends is recorded, also when its answer comes after the last tick.

A slow backend used to lose them: a 4-s-per-answer server answered 13 requests and the
store held 3 calls, so its fallbacks were under-counted. Now the last tick carries each
call the trial will never apply: ``late`` (it answered, or falls due, after the end; its
fallback flag kept) or ``cancelled`` (still running when the trial ended).
"""

from __future__ import annotations

import threading
import time

import pytest
from helpers import built_in_pm
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.framework.humans import ScriptedHuman
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.framework.trial_log import call_row
from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.caller import CallRecord
from hrtml_core.reasoning.requests import Completion, Request, RequestKind
from hrtml_core.store import Store


class Slow(Backend):
    """The rules' answers, each standing for `seconds` of latency (a slow server);
    `broken` kinds answer nonsense (so the rules fall back for them)."""

    name = "slow"

    def __init__(self, seconds: float, broken: frozenset[RequestKind] = frozenset()) -> None:
        self.seconds = seconds
        self.broken = broken
        self.rules = RulesBackend()
        self.asked = 0
        self._lock = threading.Lock()

    def complete(self, request: Request) -> Completion:
        with self._lock:
            self.asked += 1
        if request.kind in self.broken:
            return Completion(text="{}", virtual_seconds=self.seconds)
        done = self.rules.complete(request)
        done.virtual_seconds = self.seconds
        return done


@pytest.mark.parametrize("broken", [frozenset(), frozenset({RequestKind.ASSIGN})])
def test_a_slow_backend_has_every_call_it_answered_in_the_store(tmp_path, broken):
    backend = Slow(4.0, broken)
    store = Store(tmp_path / "s.db")
    # Without asking ahead, the robot's last assign is still on its way at the end (with
    # it, the last one may be answered in time: tests/test_ask_ahead.py has that case).
    session = Session(SessionConfig(layout="easy", mode="passive", seconds=20,
                                    ask_ahead=False),
                      ScriptedHuman(), pm=built_in_pm(), sink=store, backend=backend)
    summary = session.run()
    calls = store.backend_calls(summary.trial_id)
    attempts = sum(c.attempts for c in calls if c.outcome != "cancelled")
    assert attempts == backend.asked  # every request the backend answered is there
    assert summary.calls == len(calls)
    assert summary.fallbacks == sum(c.fallback for c in calls)
    late = [c for c in calls if c.outcome == "late"]
    assert late, [c.outcome for c in calls]  # 4 s answers: the last ones come after the end
    assert all("after the trial's last tick" in (c.error or "") for c in late)
    last = max(t.tick for t in store.ticks(summary.trial_id))
    assert {c.tick for c in late} == {last}  # written with the last tick
    if broken:  # a late fallback is still a fallback
        assert any(c.fallback for c in late if c.kind == "assign")
    store.close()


class Stuck(Backend):
    """Answers everything at once but one kind, which waits until released (after its
    first `after` calls: the first assignment is asked before the clock starts)."""

    name = "stuck"

    def __init__(self, kind: RequestKind = RequestKind.ASSIGN, after: int = 0) -> None:
        self.rules = RulesBackend()
        self.kind = kind
        self.after = after
        self.release = threading.Event()
        self.answered = threading.Event()

    def complete(self, request: Request) -> Completion:
        if request.kind == self.kind:
            self.after -= 1
            if self.after >= 0:
                return self.rules.complete(request)
            self.release.wait(30)
            self.answered.set()
        return self.rules.complete(request)


def test_a_call_still_running_when_a_wall_clock_trial_ends_is_recorded_cancelled(tmp_path):
    backend = Stuck(after=1)
    store = Store(tmp_path / "s.db")
    session = Session(SessionConfig(layout="easy", mode="passive", seconds=1.0,
                                    virtual_clock=False),
                      ScriptedHuman(), pm=built_in_pm(), sink=store, backend=backend)
    try:
        summary = session.run()
    finally:
        backend.release.set()
    calls = store.backend_calls(summary.trial_id)
    cancelled = [c for c in calls if c.outcome == "cancelled"]
    assert [c.kind for c in cancelled] == ["assign"]
    assert not cancelled[0].fallback and "still running" in cancelled[0].error
    assert summary.calls == len(calls)
    store.close()


def test_a_suggestion_that_answers_after_the_end_is_recorded_once(tmp_path):
    """A suggestion records its own call when it answers; one still running at the end is
    recorded cancelled then, and its answer, coming later, adds nothing: no second row,
    no extra tick."""
    backend = Stuck(RequestKind.SUGGEST)
    store = Store(tmp_path / "s.db")
    session = Session(SessionConfig(layout="easy", mode="active", seconds=1.0,
                                    suggest_every=0.25, virtual_clock=False),
                      ScriptedHuman(), pm=built_in_pm(), sink=store, backend=backend)
    try:
        summary = session.run()
    finally:
        backend.release.set()
    assert backend.answered.wait(10)
    time.sleep(0.3)  # let the suggestion's thread finish its bookkeeping
    calls = store.backend_calls(summary.trial_id)
    suggests = [c for c in calls if c.kind == "suggest"]
    assert [c.outcome for c in suggests] == ["cancelled"]
    assert summary.calls == session.calls == len(calls)  # the late answer added nothing
    ticks = store.ticks(summary.trial_id)
    assert len(ticks) == summary.ticks == session.ticks_total
    store.close()


def _record(outcome: str, fallback: bool) -> CallRecord:
    return CallRecord(kind="assign", backend="b", latency_ms=1.0, outcome=outcome,
                      fallback=fallback)


@pytest.mark.parametrize(("outcome", "fallback", "stored"), [
    ("ok", False, "ok"),
    ("invalid", True, "fallback"),
    ("timeout", True, "fallback"),
    ("error", True, "fallback"),
    ("late", False, "late"),
    ("late", True, "late"),      # the flag keeps the fallback counted
    ("cancelled", False, "cancelled"),
])
def test_how_a_call_ended_is_stored(outcome, fallback, stored):
    row = call_row(_record(outcome, fallback))
    assert row.outcome == stored and row.fallback == fallback
