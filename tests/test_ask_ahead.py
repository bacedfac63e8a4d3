"""Ask ahead: a slow backend is asked for the robot's next subtask while it works, so the
robot stands idle less; a prefetched answer is applied only if still takeable; every
prefetched call is recorded once; inline backends (rules) play exactly as before."""

from __future__ import annotations

import pytest
from helpers import Follower, built_in_pm, start_situation
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.framework.ahead import LABEL, project, ticks_left
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.framework.sink import MemorySink
from hrtml_core.graph.subtask import Status, TaskType
from hrtml_core.kitchen.rules import Kitchen
from hrtml_core.kitchen.state import item_name
from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.requests import Completion, Request
from hrtml_core.store import Store


class Slow(Backend):
    """The rules' answers, each standing for `seconds` of simulated latency (as `degraded`
    reports it: `Completion.virtual_seconds`), so the virtual clock charges it."""

    name = "slow"

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.rules = RulesBackend()
        self.asked = 0

    def complete(self, request: Request) -> Completion:
        self.asked += 1
        done = self.rules.complete(request)
        done.virtual_seconds = self.seconds
        return done


def _play(backend, ask_ahead: bool, seconds: float = 60, sink=None, mode="passive"):
    free_ticks = []
    session = Session(SessionConfig(layout="easy", mode=mode, seconds=seconds,
                                    ask_ahead=ask_ahead),
                      Follower("easy"), pm=built_in_pm(), backend=backend, sink=sink,
                      on_tick=lambda s: free_ticks.append(
                          s.manager.assigned_to("robot") is None))
    return session, session.run(), sum(free_ticks)


def test_a_slow_backend_leaves_the_robot_idle_fewer_ticks_with_ask_ahead():
    _, without, free_without = _play(Slow(1.0), ask_ahead=False)
    _, with_, free_with = _play(Slow(1.0), ask_ahead=True)
    assert without.extra["ahead_asked"] == 0
    assert with_.extra["ahead_used"] > 0
    # The robot waits for an assignment fewer ticks, and is without a subtask fewer ticks.
    assert with_.extra["robot_waiting_ticks"] < without.extra["robot_waiting_ticks"]
    assert free_with < free_without
    assert with_.soups >= without.soups


def _calls(sink: MemorySink):
    return [c for t in sink.trials[0].ticks for c in t.calls]


def test_prefetched_calls_are_recorded_under_their_own_kind_with_what_became_of_them():
    sink = MemorySink()
    _, summary, _ = _play(Slow(1.0), ask_ahead=True, sink=sink)
    ahead = [c for c in _calls(sink) if c.kind == LABEL]
    used = [c for c in ahead if c.outcome == "ok"]
    discarded = [c for c in ahead if c.outcome == "discarded"]
    assert len(used) == summary.extra["ahead_used"] > 0
    assert len(discarded) == summary.extra["ahead_discarded"]
    assert all("dropped at" in c.error or "trial ended" in c.error for c in discarded)
    assert summary.extra["ahead_asked"] == len(ahead)  # each asked once, recorded once


@pytest.mark.parametrize("seconds", [1.0, 2.5, 4.0])
def test_every_call_a_slow_backend_answered_is_stored_once_with_ask_ahead(tmp_path, seconds):
    backend = Slow(seconds)
    store = Store(tmp_path / "s.db")
    session = Session(SessionConfig(layout="easy", mode="active", seconds=30),
                      Follower("easy"), pm=built_in_pm(), sink=store, backend=backend)
    summary = session.run()
    calls = store.backend_calls(summary.trial_id)
    assert sum(c.attempts for c in calls if c.outcome != "cancelled") == backend.asked
    assert summary.calls == len(calls)
    assert summary.extra["ahead_asked"] == sum(c.kind == LABEL for c in calls)
    store.close()


def test_a_prefetched_answer_no_longer_takeable_when_the_robot_is_free_is_not_applied():
    sink = MemorySink()
    session = Session(SessionConfig(layout="easy", mode="passive", seconds=60),
                      Follower("easy"), pm=built_in_pm(), backend=Slow(1.0), sink=sink)
    session.start()

    def waiting_pick():
        p = session.ahead.prefetch
        sid = p.result.answer.robot_subtask if p is not None and p.result else None
        busy = session.manager.assigned_to("robot") is not None
        return sid if busy and sid is not None and sid in session.graph else None

    # Play until an answer asked ahead has come while the robot is still on its step.
    while session.tick() and waiting_pick() is None:
        pass
    sid = waiting_pick()
    assert sid is not None, "no answer asked ahead came while the robot worked"
    # Meanwhile that subtask is done by someone else (out of order, as the Manager allows).
    session.graph.mark(sid, Status.SUCCESS)
    discarded = session.ahead.discarded
    robot_got = []
    while session.ahead.prefetch is not None and session.tick():
        robot_got.append(session.manager.assigned_to("robot"))
    assert sid not in robot_got  # never given to the robot
    dropped = [c for c in _calls(sink) if c.kind == LABEL and c.outcome == "discarded"]
    assert dropped and f"subtask {sid}" in dropped[-1].error
    assert session.ahead.discarded == discarded + 1


def test_rules_play_exactly_as_without_ask_ahead():
    runs = []
    for ahead in (True, False):
        sink = MemorySink()
        _, summary, _ = _play(None, ask_ahead=ahead, sink=sink, mode="active")
        ticks = sink.trials[0].ticks
        runs.append((summary.score, [(t.robot_action, t.human_action) for t in ticks],
                     [c.kind for c in _calls(sink)]))
        assert summary.extra["ahead_asked"] == 0
    assert runs[0] == runs[1]


def test_the_projection_is_the_situation_once_the_robot_s_step_is_done():
    s = start_situation("easy")
    graph = s.graph
    get = next(n for n in graph.ready() if n.task_type == TaskType.GETTING)
    graph.update(get.id, status=Status.EXECUTING, assignee="robot")
    s = s.__class__(**{**s.__dict__, "assigned": {"robot": get.id, "human": None}})
    ahead = project(s, Kitchen(s.layout), get.id)
    assert ahead.graph is not graph and graph.get(get.id).status == Status.EXECUTING
    assert ahead.graph.get(get.id).status == Status.SUCCESS
    put = next(n for n in ahead.graph.subtasks if get.id in n.parents)
    assert put.status == Status.READY_TO_EXECUTE  # the graph's own propagation
    robot = ahead.state.chefs[s.robot]
    assert item_name(robot.held) == get.item
    target_cells = {s.layout.positions[t].cell for t in get.targets}
    facing_cell = (robot.cell[0] + robot.facing[0], robot.cell[1] + robot.facing[1])
    assert facing_cell in target_cells  # where the step ends: facing its target
    assert ahead.state.chefs[s.human] == s.state.chefs[s.human]
    assert ahead.state.timestep == s.state.timestep + ticks_left(get, s)
    assert ahead.free == ("robot",) and ahead.assigned["robot"] is None


def test_an_idle_robot_waiting_on_the_human_s_step_gets_its_next_one_when_that_is_done():
    """With nothing to take until the human's step is done, the robot's next subtask is
    asked on the situation after that step, and applied once it is done."""
    session = Session(SessionConfig(layout="easy", mode="passive", seconds=60),
                      Follower("easy"), pm=built_in_pm(), backend=Slow(0.5))
    taken = []
    take = session.ahead.take

    def watch(now, tick):
        p = session.ahead.prefetch
        outcome = take(now, tick)
        if outcome is not None and p.who == "human":
            done = now.graph.get(p.after).status if p.after in now.graph else None
            taken.append((p, outcome, now.assigned["human"], done))
        elif p is not None and p.who == "human" and p.result is not None:
            assert now.assigned["human"] == p.after  # kept while the human is on it
        return outcome

    session.ahead.take = watch
    session.run()
    applied = [(p, human, done) for p, outcome, human, done in taken
               if outcome.answer is not None]
    assert applied, "no answer asked ahead of the human's step was applied"
    for p, human, done in applied:
        assert human != p.after and done == Status.SUCCESS  # done when it was applied


def test_a_replay_gives_the_applied_prefetched_answers_as_assign_and_skips_the_unapplied(
        tmp_path):
    from hrtml_plugins.llm_backends.replay import ReplayBackend

    from hrtml_core.framework.records import UNAPPLIED

    store = Store(tmp_path / "s.db")
    session = Session(SessionConfig(layout="easy", mode="passive", seconds=30),
                      Follower("easy"), pm=built_in_pm(), sink=store, backend=Slow(2.5))
    summary = session.run()
    calls = store.backend_calls(summary.trial_id)
    store.close()
    assert any(c.kind == LABEL and c.outcome == "ok" for c in calls)
    assert any(c.outcome in UNAPPLIED for c in calls)  # discarded or late ones exist
    used = [c for c in calls if c.kind in ("assign", LABEL) and c.outcome not in UNAPPLIED]
    replay = ReplayBackend(tmp_path / "s.db", summary.trial_id)
    assert replay.remaining["assign"] == len(used)
    assert LABEL not in replay.remaining
