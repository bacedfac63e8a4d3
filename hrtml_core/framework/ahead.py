"""Ask ahead: the robot's next assignment is asked while it still works on its current step.

On the virtual clock a call's latency is charged in ticks, and the Manager asks ASSIGN
only once a chef is free, so with a slow backend the robot stands still for every
assign call (about 14 s of a 60-s trial with the bundled model). So, while the robot is
on a subtask whose remaining cost (ticks) is within the expected latency of an ASSIGN
call, ask ASSIGN for its *next* subtask on a projected situation (:func:`project`): the
graph with the current subtask done (statuses propagated as the graph does), the robot
where that subtask ends, holding what it will hold. When the robot becomes free, the
answer is applied at once if it is still takeable then (re-checked against the state
as it is, by `reasoning.checks`), else dropped and ASSIGN asked as before.

Expected latency: the longest of the session's last `WINDOW` assign calls (their charged
latency, `CallRecord.latency_ms`), in whole ticks as `CallRunner` charges them. Asking
a little early only risks an answer gone stale (it is then discarded); asking late
leaves the robot idle, so the estimate leans long. A backend whose answers take less
than a tick (rules, and `local+rules`' assign, answered by rules) is never asked ahead:
its answer would be applied at once anyway. Inline backends are never asked ahead.

Honest records: a prefetched call is recorded as kind ``assign_ahead`` when its fate is
known: as answered when applied, with outcome ``discarded`` (and why) when not; one
still on its way when the trial ends is ``late`` or ``cancelled`` like any call.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

from hrtml_core.framework.calls import CallRunner
from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import feasible
from hrtml_core.graph.subtask import Status, Subtask, TaskType
from hrtml_core.kitchen.rules import Kitchen
from hrtml_core.kitchen.state import Chef, Item, KitchenState, Soup, item_name
from hrtml_core.reasoning.caller import CallRecord, CallResult, Reasoner
from hrtml_core.reasoning.checks import check_answer, takeable
from hrtml_core.reasoning.instructions import cost_from, nearest_target
from hrtml_core.reasoning.requests import AssignmentAnswer, RequestKind, Situation

LABEL = "assign_ahead"
"""The call runner's label and the stored kind of a prefetched ASSIGN call."""
DISCARDED = "discarded"
"""Outcome of a prefetched answer that was never applied (`records.Outcome`)."""
WINDOW = 8
"""Assign calls the latency estimate looks back on."""
ASSIGN_KINDS = frozenset({RequestKind.ASSIGN.value, LABEL})


@dataclass
class Prefetch:
    """One ASSIGN call asked ahead for the robot."""

    after: int
    """The robot's subtask the projection took as done."""
    graph: SubtaskGraph
    """The live graph it was asked about (a new order's graph makes it meaningless)."""
    asked_tick: int
    result: CallResult | None = None
    answered_tick: int | None = None


@dataclass
class Outcome:
    """What became of a prefetched answer when the robot was free (see `AskAhead.take`)."""

    answer: AssignmentAnswer | None
    """The answer to apply, or None (discarded: ask as before)."""
    record: CallRecord


class AskAhead:
    """The session's prefetch of the robot's next assignment: at most one at a time."""

    def __init__(self, enabled: bool, tick_seconds: float) -> None:
        self.enabled = enabled
        self.tick_seconds = tick_seconds
        self._latencies: deque[float] = deque(maxlen=WINDOW)
        self.prefetch: Prefetch | None = None
        self._tried: tuple[int, int] | None = None
        """(subtask, id of graph) last found to offer the robot nothing next."""
        self.asked = self.used = self.discarded = 0
        self.waiting_ticks = 0
        """Ticks the robot stood without a subtask while an assignment for it was asked."""

    # ----------------------------------------------------------- estimate --
    def observe(self, record: CallRecord) -> None:
        """Learn the latency of an assign call (prefetched or not) the session recorded."""
        if record.kind in ASSIGN_KINDS and record.attempts > 0:
            self._latencies.append(record.latency_ms / 1000)

    def expected_ticks(self) -> int:
        """Ticks an assign answer is expected to lag (0: none measured yet, or instant)."""
        if not self._latencies:
            return 0
        return math.floor(max(self._latencies) / self.tick_seconds)

    # -------------------------------------------------------------- asking --
    @property
    def in_flight(self) -> bool:
        return self.prefetch is not None and self.prefetch.result is None

    def due(self, situation: Situation, robot_subtask: int | None) -> bool:
        """Whether to ask ahead now: the robot's step ends within an answer's lag."""
        graph = situation.graph
        if not self.enabled or self.prefetch is not None or robot_subtask is None \
                or graph is None or robot_subtask not in graph:
            return False
        if self._tried == (robot_subtask, id(graph)):
            return False
        lag = self.expected_ticks()
        left = ticks_left(graph.get(robot_subtask), situation)
        return lag > 0 and left is not None and left <= lag

    def projected(self, situation: Situation, kitchen: Kitchen, robot_subtask: int
                  ) -> Situation | None:
        """The situation to ask about, or None when it offers the robot nothing to take
        (not asked again for this subtask)."""
        ahead = project(situation, kitchen, robot_subtask)
        taken = {sid for sid in ahead.assigned.values() if sid is not None}
        if not takeable(ahead, "robot", taken, preferences=False):
            self._tried = (robot_subtask, id(situation.graph))
            return None
        return ahead

    def ask(self, now: Situation, robot_subtask: int | None, kitchen: Kitchen,
            reasoner: Reasoner, runner: CallRunner, tick: int) -> None:
        """Ask for the robot's next subtask beside the loop, if it is `due`; the answer
        waits in `prefetch` for `take`."""
        if not self.due(now, robot_subtask) or runner.busy(LABEL):
            return
        assert robot_subtask is not None and now.graph is not None
        projected = self.projected(now, kitchen, robot_subtask)
        if projected is None:
            return
        request = reasoner.prepare(RequestKind.ASSIGN, projected)
        prefetch = self.prefetch = Prefetch(robot_subtask, now.graph, tick)
        self.asked += 1

        def answered(result: CallResult) -> None:
            prefetch.result = result
            prefetch.answered_tick = runner.tick

        runner.submit(LABEL, lambda: labelled(reasoner.run(request)), answered, tick,
                      kind=LABEL)

    # ------------------------------------------------------------- taking --
    def take(self, now: Situation, tick: int) -> Outcome | None:
        """The robot is free: the prefetched answer, if one has come, applied or not.

        `now` is the ASSIGN situation as it is (the Manager's `prepare`). None while
        nothing has come yet.
        """
        p = self.prefetch
        if p is None or p.result is None:
            return None
        self.prefetch = None
        record = p.result.record
        answer = p.result.answer
        assert isinstance(answer, AssignmentAnswer)
        problem = self._problem(p, answer, now)
        if problem is None:
            self.used += 1
            return Outcome(answer.model_copy(update={"human_subtask": None,
                                                     "instruction": ""}), record)
        self.discarded += 1
        return Outcome(None, _discarded(record, f"asked at tick {p.asked_tick}, answered at "
                                                f"{p.answered_tick}, dropped at {tick}: "
                                                f"{problem}"))

    def _problem(self, p: Prefetch, answer: AssignmentAnswer, now: Situation) -> str | None:
        """Why the prefetched answer cannot be applied now (None: it can)."""
        if now.graph is not p.graph:
            return "the graph was replaced (a new order)"
        sid = answer.robot_subtask
        if sid is None:
            return "it gave the robot nothing"
        robot_only = AssignmentAnswer(robot_subtask=sid, human_subtask=None)
        problems = check_answer(RequestKind.ASSIGN, robot_only, now)
        if problems:
            return "; ".join(problems)
        taken = {s for s in now.assigned.values() if s is not None}
        if sid not in {n.id for n, _ in takeable(now, "robot", taken, preferences=False)}:
            return f"subtask {sid} is no longer takeable by the robot"
        return None

    def forget(self) -> None:
        """A new graph: what was asked about the old one is void (recorded when taken or
        at the end)."""
        self._tried = None

    def close(self, tick: int) -> list[CallRecord]:
        """The trial ended: an answer that came but was never needed is discarded; one
        still on its way is the call runner's to record (late, cancelled)."""
        p, self.prefetch = self.prefetch, None
        if p is None or p.result is None:
            return []
        self.discarded += 1
        return [_discarded(p.result.record, f"asked at tick {p.asked_tick}, answered at "
                                            f"{p.answered_tick}; the robot was still on "
                                            f"its step when the trial ended at tick {tick}")]

    def tick(self, robot_free: bool, asked_for_robot: bool) -> None:
        """Count a tick the robot waited for an assignment (after the assign phase)."""
        if robot_free and (asked_for_robot or self.in_flight):
            self.waiting_ticks += 1

    def stats(self) -> dict[str, int]:
        return {"ahead_asked": self.asked, "ahead_used": self.used,
                "ahead_discarded": self.discarded, "robot_waiting_ticks": self.waiting_ticks}


def labelled(result: CallResult) -> CallResult:
    """A prefetched call's result, its record under its own kind."""
    return replace(result, record=replace(result.record, kind=LABEL))


def _discarded(record: CallRecord, why: str) -> CallRecord:
    return replace(record, outcome=DISCARDED,
                   error=f"{why}; {record.error}" if record.error else why)


# ----------------------------------------------------------------- projection --

def ticks_left(node: Subtask, situation: Situation) -> int | None:
    """Ticks until the robot is free of `node`: the actions to reach it, plus the interact
    (a move ends on arrival). None when it cannot get there."""
    robot = situation.state.chefs[situation.robot]
    cost = cost_from(node, robot.cell, situation.costs)
    if cost is None:
        return None
    return cost + (0 if node.task_type == TaskType.MOVING else 1)


def project(situation: Situation, kitchen: Kitchen, sid: int) -> Situation:
    """The situation once the robot has done subtask `sid`: the graph with it done (and,
    as the Manager does, unfinished parents of the same item), the robot where it ends,
    holding what it will hold; nothing else moves. Only the robot is free in it."""
    assert situation.graph is not None
    graph = situation.graph.copy()
    node = graph.get(sid)
    for pid in node.parents:
        parent = graph.get(pid)
        if parent.status != Status.SUCCESS and node.item and parent.item == node.item:
            graph.mark(pid, Status.SUCCESS)
    graph.mark(sid, Status.SUCCESS)
    left = ticks_left(node, situation) or 0
    state = _robot_after(situation, kitchen, node)
    state = state._replace(timestep=situation.state.timestep + left)
    assigned = {**situation.assigned, "robot": None}
    return replace(situation, graph=graph, state=state, free=("robot",), assigned=assigned,
                   events=[], previous=None)


def _robot_after(s: Situation, kitchen: Kitchen, node: Subtask) -> KitchenState:
    """The kitchen with the robot where `node` ends and holding what it leaves it with:
    the kitchen's own interact from there when that gives the hands the subtask means
    (a soup not yet cooked does not: then only the robot is moved)."""
    state = s.state
    robot = state.chefs[s.robot]
    human_cell = state.chefs[s.human].cell
    if node.task_type == TaskType.MOVING:
        cell = tuple(node.destination) if node.destination else robot.cell
        return _with_robot(state, s.robot, Chef(cell, robot.facing, robot.held))
    expected = _held_after(node, robot.held, state, s)
    target = nearest_target(node, robot.cell, s.costs)
    goals = [g for g in s.costs.goal_states(target) if g[0] != human_cell] \
        if target is not None else []
    if not goals:
        return _with_robot(state, s.robot, Chef(robot.cell, robot.facing, expected))
    cell, facing = min(goals, key=lambda g: (s.costs.distance(robot.cell, g[0]) or 0, g))
    there = _with_robot(state, s.robot, Chef(cell, facing, robot.held))
    if feasible(node, robot.held, s.layout):
        stepped = kitchen.step(there, s.seats.joint({"robot": "interact", "human": "stay"}))
        done = stepped.state.chefs[s.robot]
        if item_name(done.held) == item_name(expected):
            return stepped.state  # the human stayed: only the robot and what it used moved
    return _with_robot(there, s.robot, Chef(cell, facing, expected))


def _held_after(node: Subtask, held: Item | None, state: KitchenState, s: Situation
                ) -> Item | None:
    """What the robot holds once `node` is done (HRT-ML's type constraints)."""
    if node.task_type != TaskType.GETTING:
        return None  # a put leaves the hands empty, and cooking needs them empty
    if node.item != "soup":
        return node.item
    for t in node.targets:
        found = state.objects.get(s.layout.positions[t].cell)
        if isinstance(found, Soup):
            return found
    return Soup(tuple(s.order.ingredients) if s.order else ())


def _with_robot(state: KitchenState, robot: int, chef: Chef) -> KitchenState:
    return state._replace(chefs=_chefs(state, robot, chef))


def _chefs(state: KitchenState, index: int, chef: Chef) -> tuple[Chef, Chef]:
    chefs = list(state.chefs)
    chefs[index] = chef
    return (chefs[0], chefs[1])


__all__ = ["DISCARDED", "LABEL", "AskAhead", "Outcome", "Prefetch", "labelled", "project",
           "ticks_left"]
