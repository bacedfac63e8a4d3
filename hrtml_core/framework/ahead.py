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

Likewise while the robot is free with nothing it could take until the human's step is
done: the robot's next subtask is asked on the situation after the human's step
(projected the same way), kept until that step is done, then applied as above. A free
robot is still asked for meanwhile, as before (the human may be stuck on it).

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
from hrtml_core.graph.progress import feasible, finish_parents_of_same_item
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
    """The subtask the projection took as done: the robot's, or the human's while the
    robot has nothing to take until it is done."""
    who: str
    graph: SubtaskGraph
    """The live graph it was asked about (a new order's graph makes it meaningless)."""
    asked_tick: int
    result: CallResult | None = None
    answered_tick: int | None = None

    def dropped(self, why: str) -> CallRecord:
        """The answer's record as discarded, saying when it was asked and answered, and why."""
        assert self.result is not None
        record = self.result.record
        note = f"asked at tick {self.asked_tick}, answered at {self.answered_tick}{why}"
        return replace(record, outcome=DISCARDED,
                       error=f"{note}; {record.error}" if record.error else note)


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
        self._tried: tuple[str, int, int] | None = None
        """(whose, subtask, id of graph) last found to offer the robot nothing next."""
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
    def covers_robot(self, human_task: int | None) -> bool:
        """An answer asked ahead is what a free robot gets next: one for the robot's own
        step, or for the human's once that is done. Meanwhile the robot is not asked
        for (while the human still works, it is, as before: the human may be stuck)."""
        p = self.prefetch
        return p is not None and not (p.who == "human" and human_task == p.after)

    def step_to_wait_for(self, now: Situation, asking_robot: bool) -> tuple[str, int] | None:
        """(who, subtask) whose end to ask ahead of now, or None: the robot's step when it
        ends within an answer's lag; or, while the robot is free with nothing it could
        take and not being asked for, the human's step when that ends within the lag
        (what the robot does next waits on it)."""
        graph = now.graph
        if not self.enabled or self.prefetch is not None or graph is None:
            return None
        lag = self.expected_ticks()
        if lag <= 0:
            return None
        robot, human = now.assigned.get("robot"), now.assigned.get("human")
        if robot is not None:
            who, sid = "robot", robot
        elif human is not None and not asking_robot and not takeable(
                now, "robot", {human}, preferences=False):
            who, sid = "human", human
        else:
            return None
        if sid not in graph or self._tried == (who, sid, id(graph)):
            return None
        left = ticks_left(graph.get(sid), now, who)
        return (who, sid) if left is not None and left <= lag else None

    def projected(self, situation: Situation, kitchen: Kitchen, who: str, sid: int
                  ) -> Situation | None:
        """The situation to ask about, or None when it offers the robot nothing to take
        (not asked again for this subtask)."""
        ahead = project(situation, kitchen, sid, who)
        if not takeable(ahead, "robot", ahead.taken, preferences=False):
            self._tried = (who, sid, id(situation.graph))
            return None
        return ahead

    def ask(self, now: Situation, asking_robot: bool, kitchen: Kitchen, reasoner: Reasoner,
            runner: CallRunner, tick: int) -> list[CallRecord]:
        """Ask for the robot's next subtask beside the loop when one is due
        (`step_to_wait_for`); the answer waits in `prefetch` for `take`. `asking_robot`:
        an ASSIGN for the robot is on its way already. Returns the record of an answer
        that waited for the human's step and is void now that the robot got another."""
        p = self.prefetch
        if p is not None and p.who == "human" and now.assigned.get("robot") is not None:
            if p.result is None:
                return []  # void, but still on its way: dropped once it has come
            self.prefetch = None
            self.discarded += 1
            return [p.dropped(f", dropped at {tick}: the robot was given a step before the "
                              "human's was done")]
        step = self.step_to_wait_for(now, asking_robot)
        if step is None or runner.busy(LABEL):
            return []
        who, sid = step
        assert now.graph is not None
        projected = self.projected(now, kitchen, who, sid)
        if projected is None:
            return []
        request = reasoner.prepare(RequestKind.ASSIGN, projected)
        prefetch = self.prefetch = Prefetch(sid, who, now.graph, tick)
        self.asked += 1

        def answered(result: CallResult) -> None:
            prefetch.result = result
            prefetch.answered_tick = runner.tick

        runner.submit(LABEL, lambda: labelled(reasoner.run(request)), answered, tick,
                      kind=LABEL)
        return []

    # ------------------------------------------------------------- taking --
    @property
    def answered(self) -> bool:
        """A prefetched answer has come and waits to be taken."""
        return self.prefetch is not None and self.prefetch.result is not None

    def take(self, now: Situation, tick: int) -> Outcome | None:
        """The robot is free: the prefetched answer, if one has come, applied or not.

        `now` is the ASSIGN situation as it is (the Manager's `prepare`). None while
        nothing has come yet.
        """
        p = self.prefetch
        if p is None or p.result is None:
            return None
        waiting = p.who == "human" and now.graph is p.graph and \
            now.assigned.get("human") == p.after
        robot_has_work = waiting and takeable(now, "robot", now.taken, preferences=False)
        if waiting and not robot_has_work:
            return None  # the human's step the answer follows is not done yet
        self.prefetch = None
        record = p.result.record
        answer = p.result.answer
        assert isinstance(answer, AssignmentAnswer)
        problem = "the robot can take work before the human's step is done" \
            if robot_has_work else self._problem(p, answer, now)
        if problem is None:
            self.used += 1
            return Outcome(answer.model_copy(update={"human_subtask": None,
                                                     "instruction": ""}), record)
        self.discarded += 1
        return Outcome(None, p.dropped(f", dropped at {tick}: {problem}"))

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
        if sid not in {n.id for n, _ in takeable(now, "robot", now.taken, preferences=False)}:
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
        return [p.dropped(f"; the robot was still on its step when the trial ended at "
                          f"tick {tick}")]

    def tick(self, robot_free: bool, asked_for_robot: bool, human_task: int | None) -> None:
        """Count a tick the robot waited for an assignment (after the assign phase): one
        asked for it is on its way (not: an answer that waits for the human's step)."""
        coming = self.covers_robot(human_task) and self.prefetch is not None and \
            self.prefetch.result is None
        if robot_free and (asked_for_robot or coming):
            self.waiting_ticks += 1

    def stats(self) -> dict[str, int]:
        return {"ahead_asked": self.asked, "ahead_used": self.used,
                "ahead_discarded": self.discarded, "robot_waiting_ticks": self.waiting_ticks}


def labelled(result: CallResult) -> CallResult:
    """A prefetched call's result, its record under its own kind."""
    return replace(result, record=replace(result.record, kind=LABEL))


# ----------------------------------------------------------------- projection --

def ticks_left(node: Subtask, situation: Situation, who: str = "robot") -> int | None:
    """Ticks until chef `who` is free of `node`: the actions to reach it, plus the
    interact (a move ends on arrival). None when it cannot get there."""
    chef = situation.state.chefs[situation.chef_index(who)]
    cost = cost_from(node, chef.cell, situation.costs)
    if cost is None:
        return None
    return cost + (0 if node.task_type == TaskType.MOVING else 1)


def project(situation: Situation, kitchen: Kitchen, sid: int, who: str = "robot"
            ) -> Situation:
    """The situation once chef `who` has done subtask `sid`: the graph with it done (and,
    as the Manager does, unfinished parents of the same item), the chef where it ends,
    holding what it will hold; nothing else moves. Only the robot is free in it."""
    assert situation.graph is not None
    graph = situation.graph.copy()
    node = graph.get(sid)
    finish_parents_of_same_item(graph, node)
    graph.mark(sid, Status.SUCCESS)
    left = ticks_left(node, situation, who) or 0
    state = _chef_after(situation, kitchen, node, who)
    state = state._replace(timestep=situation.state.timestep + left)
    assigned = {**situation.assigned, who: None}
    return replace(situation, graph=graph, state=state, free=("robot",), assigned=assigned,
                   events=[], previous=None)


def _chef_after(s: Situation, kitchen: Kitchen, node: Subtask, who: str) -> KitchenState:
    """The kitchen with chef `who` where `node` ends and holding what it leaves it with:
    the kitchen's own interact from there when that gives the hands the subtask means
    (a soup not yet cooked does not: then only the chef is moved)."""
    state = s.state
    me = s.chef_index(who)
    chef = state.chefs[me]
    other_cell = state.chefs[1 - me].cell
    if node.task_type == TaskType.MOVING:
        cell = tuple(node.destination) if node.destination else chef.cell
        return _with_chef(state, me, Chef(cell, chef.facing, chef.held))
    expected = _held_after(node, state, s)
    target = nearest_target(node, chef.cell, s.costs)
    goals = [g for g in s.costs.goal_states(target) if g[0] != other_cell] \
        if target is not None else []
    if not goals:
        return _with_chef(state, me, Chef(chef.cell, chef.facing, expected))
    cell, facing = min(goals, key=lambda g: (s.costs.distance(chef.cell, g[0]) or 0, g))
    there = _with_chef(state, me, Chef(cell, facing, chef.held))
    if feasible(node, chef.held, s.layout):
        other = "human" if who == "robot" else "robot"
        stepped = kitchen.step(there, s.seats.joint({who: "interact", other: "stay"}))
        if item_name(stepped.state.chefs[me].held) == item_name(expected):
            return stepped.state  # the other stayed: only this chef and what it used moved
    return _with_chef(there, me, Chef(cell, facing, expected))


def _held_after(node: Subtask, state: KitchenState, s: Situation) -> Item | None:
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


def _with_chef(state: KitchenState, index: int, chef: Chef) -> KitchenState:
    chefs = list(state.chefs)
    chefs[index] = chef
    return state._replace(chefs=(chefs[0], chefs[1]))


__all__ = ["DISCARDED", "LABEL", "AskAhead", "Outcome", "Prefetch", "labelled", "project",
           "ticks_left"]
