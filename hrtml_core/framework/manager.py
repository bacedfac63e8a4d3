"""The Manager: assigns subtasks to the robot and the human, and tracks their status.

Assignment goes through the reasoning backend (request kind ASSIGN), whose
answer is checked against the game. Status is monitored exactly from the
kitchen's events (see `hrtml_core.graph.progress`); when a backend judge is enabled, its
verdicts are compared with the events and disagreements are logged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import arrived, feasible, finish_parents_of_same_item, finishes
from hrtml_core.graph.subtask import OPEN_STATUSES, Role, Status, Subtask, TaskType
from hrtml_core.kitchen.seats import Seats
from hrtml_core.kitchen.state import Event, EventKind, KitchenState
from hrtml_core.reasoning.caller import CallRecord, Reasoner
from hrtml_core.reasoning.checks import check_answer, takeable
from hrtml_core.reasoning.instructions import cost_from
from hrtml_core.reasoning.requests import AssignmentAnswer, RequestKind, Situation, StatusAnswer

ROLES: tuple[Role, Role] = ("robot", "human")

STALE_TICKS = 4
"""Ticks without the human getting closer to its subtask before the robot may take it over."""


def overdue_limit(planned: int) -> int:
    """Ticks a subtask may run before it is failed and reassigned: far past its cost."""
    return 3 * planned + 20


@dataclass
class StatusChange:
    subtask: int
    name: str
    old: str
    new: str
    chef: Role | None = None
    note: str = ""


@dataclass
class Assignment:
    robot: Subtask | None
    human: Subtask | None
    instruction: str
    record: CallRecord | None = None


@dataclass
class Judgement:
    """A tick to be judged (HRT-ML's way): the graph as it was before the tick's events,
    and the subtasks the events finished. Asked beside the loop; the events decide."""

    situation: Situation
    by_events: list[int]


@dataclass
class Manager:
    """Owns who is on what: read it through `assigned_to`/`assignments`, change it through
    `prepare`/`finish`, `release`, `forget_missing` and `reset`."""

    reasoner: Reasoner
    robot: int = 0
    record: Callable[[CallRecord], None] = lambda r: None
    use_judge: bool = False
    """Also ask the backend to judge status (HRT-ML's way); disagreements are logged."""
    disagreements: list[str] = field(default_factory=list)
    judgements: list[Judgement] = field(default_factory=list)
    """Ticks waiting to be judged (with `use_judge`); the Session asks beside the loop."""
    _assigned: dict[str, int | None] = field(default_factory=lambda: {"robot": None,
                                                                       "human": None})
    _planned: dict[str, int] = field(default_factory=lambda: {"robot": 0, "human": 0})
    _best_cost: dict[str, int] = field(default_factory=dict)
    _progress_tick: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._seats = Seats(self.robot)  # asked per event every tick: built once

    def role(self, chef: int) -> Role:
        return self._seats.role(chef)

    def index(self, role: str) -> int:
        return self._seats.index(role)

    # ------------------------------------------------------------- reading --
    def assigned_to(self, role: str) -> int | None:
        """The subtask id a chef is on, or None."""
        return self._assigned[role]

    def assignments(self) -> dict[str, int | None]:
        """Subtask id per role (a copy)."""
        return dict(self._assigned)

    def planned_cost(self, role: str) -> int:
        """What the chef's current subtask was expected to cost, in ticks, when assigned."""
        return self._planned[role]

    def free(self) -> tuple[Role, ...]:
        return tuple(r for r in ROLES if self._assigned[r] is None)

    def human_stale(self, tick: int) -> bool:
        """The human has a subtask but has not moved toward it for a while."""
        return self._assigned["human"] is not None and \
            tick - self._progress_tick.get("human", tick) >= STALE_TICKS

    def robot_may_take_over(self, graph: SubtaskGraph, situation: Situation) -> bool:
        """The free robot may take the stale human's subtask over: it could do it with
        what it holds and reach it. Else taking it back only re-assigns it to the human
        (a new instruction to read) while they carry what it needs (an onion to put)."""
        sid = self._assigned["human"]
        if self._assigned["robot"] is not None or sid is None or sid not in graph or \
                not self.human_stale(situation.state.timestep):
            return False
        node = graph.get(sid)
        robot = situation.state.chefs[self.index("robot")]
        return feasible(node, robot.held, situation.layout) and \
            cost_from(node, robot.cell, situation.costs) is not None

    def release_stale_human(self, graph: SubtaskGraph, situation: Situation) -> bool:
        """Before asking a slow backend: a free robot with nothing it could take gets the
        stale human's subtask offered, as the rules backend's re-ask does at once
        (`finish`), instead of one call later. True when the subtask was taken back."""
        if not self.robot_may_take_over(graph, situation):
            return False
        now = replace(situation, graph=graph, assigned=dict(self._assigned))
        if takeable(now, "robot", now.taken):
            return False
        self.release(graph, "human", "stale: offered to the robot")
        return True

    # ------------------------------------------------------------ changing --
    def reset(self) -> None:
        """A new graph: nobody has a subtask of it yet."""
        self._assigned = {"robot": None, "human": None}

    def forget_missing(self, graph: SubtaskGraph) -> None:
        """Drop assignments to subtasks the graph no longer has (a soup was served)."""
        for role in ROLES:
            if self._assigned[role] not in graph:
                self._assigned[role] = None

    # ---------------------------------------------------------- assigning --
    def prepare(self, graph: SubtaskGraph, situation: Situation, skip: tuple[str, ...] = ()
                ) -> Situation | None:
        """The situation for an ASSIGN request; None when nobody needs a subtask.

        `skip`: free chefs not to ask for (the robot, while its next subtask is being
        asked ahead: `framework.ahead`)."""
        free = tuple(r for r in self.free() if r not in skip)
        if not free or not graph.ready():
            return None
        return replace(situation, graph=graph, free=free, assigned=dict(self._assigned))

    def finish(self, graph: SubtaskGraph, result, situation: Situation) -> Assignment | None:
        """Apply an ASSIGN answer to the graph as it is now (it may have changed)."""
        self.record(result.record)
        answer = result.answer
        assert isinstance(answer, AssignmentAnswer)
        if answer.robot_subtask is None and self.reasoner.inline and \
                self.robot_may_take_over(graph, situation):
            # Keep the robot busy: the human is not doing its subtask, so it is free to take.
            self.release(graph, "human")
            situation = replace(situation, free=self.free(), assigned=dict(self._assigned))
            result = self.reasoner.call(RequestKind.ASSIGN, situation)
            self.record(result.record)
            answer = result.answer
        elif answer.robot_subtask is None and self.robot_may_take_over(graph, situation):
            self.release(graph, "human")  # the next call may give it to the robot
        return self.apply_assignment(graph, answer, situation.state, situation.costs,
                                     result.record)

    def apply_assignment(self, graph: SubtaskGraph, answer: AssignmentAnswer,
                         state: KitchenState, costs, record: CallRecord | None = None,
                         ) -> Assignment | None:
        picks: dict[str, Subtask | None] = {"robot": None, "human": None}
        for role, sid in (("robot", answer.robot_subtask), ("human", answer.human_subtask)):
            if sid is None or self._assigned[role] is not None or sid not in graph:
                continue
            node = graph.get(sid)
            if node.status not in OPEN_STATUSES or node.assignee is not None:
                continue  # taken meanwhile (answers can arrive late)
            chef = state.chefs[self.index(role)]
            status = Status.EMERGENCY if node.status == Status.EMERGENCY else Status.EXECUTING
            graph.update(sid, status=status, assignee=role, running_time=0)
            self._assigned[role] = sid
            self._planned[role] = cost_from(node, chef.cell, costs) or 0
            self._best_cost[role] = self._planned[role]
            self._progress_tick[role] = state.timestep
            picks[role] = node
        if picks["robot"] is None and picks["human"] is None:
            return None
        return Assignment(picks["robot"], picks["human"],
                          answer.instruction if picks["human"] else "", record)

    def release(self, graph: SubtaskGraph, role: str, note: str = "") -> list[StatusChange]:
        """Take a chef's subtask back (failed, overdue, or the chef did something else).

        The subtask goes back to the pool: ready again once its parents are done, a
        temporary one staying urgent. The change reports the status it really gets.
        """
        sid = self._assigned[role]
        self._assigned[role] = None
        if sid is None or sid not in graph:
            return []
        node = graph.get(sid)
        old = node.status
        if node.status == Status.SUCCESS:
            return []
        graph.update(sid, assignee=None, running_time=0,
                     status=Status.EMERGENCY if old == Status.EMERGENCY else Status.UNKNOWN)
        graph.refresh()
        return [StatusChange(sid, node.name, old.value, graph.get(sid).status.value, role,
                             note)]

    # --------------------------------------------------------- monitoring --
    def observe(self, graph: SubtaskGraph, events: list[Event], state: KitchenState,
                situation: Situation | None = None) -> list[StatusChange]:
        """Update statuses from one tick's events; returns what changed."""
        changes: list[StatusChange] = []
        done_by_events: list[int] = []
        judging = self.use_judge and situation is not None and any(
            e.chef is not None for e in events)
        before = (graph.copy(), dict(self._assigned)) if judging else None
        for event in events:
            if event.chef is None:
                continue
            role = self.role(event.chef)
            node = self._match(graph, role, event)
            if node is None:
                if event.kind == EventKind.PLACED:
                    changes += self._put_aside(graph, event)
                continue
            done_by_events.append(node.id)
            changes += self._succeed(graph, node, role)
            if event.kind == EventKind.STARTED_COOKING:
                changes += self._settle_started_pot(graph, node, event)
            if event.kind == EventKind.ADDED_TO_POT:
                self._narrow_pot(graph, event.position, node.soup)
        for role in ROLES:
            sid = self._assigned[role]
            if sid is None or sid not in graph:
                continue
            node = graph.get(sid)
            chef = state.chefs[self.index(role)]
            if arrived(node, chef.cell):
                changes += self._succeed(graph, node, role)
                continue
            node.running_time += 1
            now_cost = cost_from(node, chef.cell, graph.costs) if graph.costs else None
            if now_cost is not None and (now_cost < self._best_cost.get(role, 10**6)
                                         or now_cost == 0):
                self._best_cost[role] = now_cost
                self._progress_tick[role] = state.timestep
            if node.task_type != TaskType.MOVING and not feasible(node, chef.held, graph.layout):
                changes += self.release(graph, role,
                                        "no longer possible with what the chef holds")
            elif node.running_time > overdue_limit(self._planned[role]):
                changes += self.release(graph, role,
                                        f"failed: overdue after {node.running_time} ticks")
        if before is not None and situation is not None:
            self.judgements.append(Judgement(
                replace(situation, graph=before[0], events=events, assigned=before[1]),
                done_by_events))
        return changes

    def _match(self, graph: SubtaskGraph, role: str, event: Event) -> Subtask | None:
        """The subtask this chef's event finishes: its own first, then any other open one."""
        mine = self._assigned[role]
        if mine is not None and mine in graph and finishes(event, graph.get(mine)):
            return graph.get(mine)
        active = OPEN_STATUSES | {Status.EXECUTING}
        others = sorted((s for s in graph.subtasks if s.status in active and s.id != mine),
                        key=lambda s: s.assignee is not None)  # unassigned ones first
        for s in others:
            if finishes(event, s):
                return s
        # Done out of order (e.g. the human put an onion in before its "get" counted).
        for s in graph.subtasks:
            if s.status in (Status.NOT_READY, Status.UNKNOWN) and finishes(event, s):
                return s
        return None

    def _put_aside(self, graph: SubtaskGraph, event: Event) -> list[StatusChange]:
        """An item put down on a counter outside the plan: its "get" is to be done again.

        The get that fetched it (succeeded, its put not yet done) becomes ready
        again, with the counter as an extra place to get it from.
        """
        for s in graph.subtasks:
            if s.task_type != TaskType.GETTING or s.item != event.item or \
                    s.status != Status.SUCCESS:
                continue
            kids = [k for k in graph.subtasks if s.id in k.parents and k.item == s.item
                    and k.status != Status.SUCCESS]
            if not kids:
                continue
            if event.position not in s.targets:
                s.targets = [*s.targets, event.position]
            graph.update(s.id, status=Status.UNKNOWN, assignee=None, running_time=0)
            for k in kids:
                if k.status != Status.EXECUTING:
                    graph.update(k.id, status=Status.UNKNOWN)
            graph.refresh()
            return [StatusChange(s.id, s.name, "SUCCESS", s.status.value, None,
                                 f"the {s.item} was put down at {event.position}")]
        return []

    def _settle_started_pot(self, graph: SubtaskGraph, node: Subtask, event: Event
                            ) -> list[StatusChange]:
        """A pot started by one "Start cooking" step (a temporary one the human asked for,
        say) is started for every other step narrowed to that pot, and the ingredients not
        yet put in it are left out (the soup cooks without them): left open, those steps
        would be assigned on a cooking pot, where interacting does nothing, until overdue
        and again (a person carried a tomato to a cooking pot for 130 ticks)."""
        changes: list[StatusChange] = []
        for s in graph.subtasks:
            if s.id == node.id or s.task_type not in (TaskType.OPERATING, TaskType.PUTTING) \
                    or s.status == Status.SUCCESS or tuple(s.targets) != (event.position,):
                continue
            why = f"pot started by subtask {node.id}" if s.task_type == TaskType.OPERATING \
                else f"left out: the pot was started by subtask {node.id} without it"
            # An ingredient left out is not fetched either (its "get" steps go with it).
            fetch = [graph.get(pid) for pid in s.parents] \
                if s.task_type == TaskType.PUTTING else []
            for step in [*(f for f in fetch if f.item == s.item and
                           f.status != Status.SUCCESS), s]:
                self._unassign(step.id)
                changes.append(StatusChange(step.id, step.name, step.status.value,
                                            Status.SUCCESS.value, None, why))
                changes += self._mark_done(graph, step.id)
        return changes

    def _unassign(self, sid: int) -> None:
        """Whoever was on subtask `sid` is free of it."""
        for r in ROLES:
            if self._assigned[r] == sid:
                self._assigned[r] = None

    @staticmethod
    def _mark_done(graph: SubtaskGraph, sid: int) -> list[StatusChange]:
        """Mark `sid` done; the changes it brings to the other subtasks (readiness)."""
        return [StatusChange(other, graph.get(other).name, old.value, new.value)
                for other, old, new in graph.mark(sid, Status.SUCCESS) if other != sid]

    def _succeed(self, graph: SubtaskGraph, node: Subtask, role: str) -> list[StatusChange]:
        changes = [StatusChange(node.id, node.name, node.status.value, Status.SUCCESS.value,
                                role)]
        self._unassign(node.id)  # whoever was on it (the other chef too) is free of it
        mine = self._assigned[role]
        if mine is not None and mine != node.id:
            # The chef did another ready subtask than the one suggested: give that one back.
            changes += self.release(graph, role, f"did subtask {node.id} instead")
        finish_parents_of_same_item(graph, node)  # out-of-order completion
        return changes + self._mark_done(graph, node.id)

    def _narrow_pot(self, graph: SubtaskGraph, pot: int | None, soup: int) -> None:
        """Once the first ingredient is in a pot, the rest of this soup uses that pot."""
        if pot is None:
            return
        for s in graph.subtasks:
            if s.status == Status.SUCCESS or pot not in s.targets or len(s.targets) < 2 \
                    or s.soup != soup:
                continue
            pots = [t for t in s.targets if graph.layout.positions[t].is_pot]
            if len(pots) > 1:
                s.targets = [t for t in s.targets if t == pot or
                             not graph.layout.positions[t].is_pot]

    def compare(self, judgement: Judgement, result) -> None:
        """Log where the backend's verdict on a tick differs from what the events decided."""
        self.record(result.record)
        answer = result.answer
        assert isinstance(answer, StatusAnswer)
        situation = judgement.situation
        if check_answer(RequestKind.JUDGE, answer, situation):
            return
        if sorted(answer.finished_subtask_ids) != sorted(judgement.by_events):
            self.disagreements.append(
                f"tick {situation.state.timestep}: judge says {answer.finished_subtask_ids}, "
                f"events say {judgement.by_events}")
