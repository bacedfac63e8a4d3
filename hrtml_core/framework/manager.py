"""The Manager: assigns subtasks to the robot and the human, and tracks their status.

Assignment goes through the reasoning backend (request kind ASSIGN), whose
answer is checked against the game. Status is monitored exactly from the
kitchen's events (see `hrtml_core.graph.progress`); when a backend judge is enabled, its
verdicts are compared with the events and disagreements are logged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import arrived, feasible, finishes
from hrtml_core.graph.subtask import OPEN_STATUSES, Chef, Status, Subtask, TaskType
from hrtml_core.kitchen.state import Event, EventKind, KitchenState
from hrtml_core.reasoning.caller import CallRecord, Reasoner
from hrtml_core.reasoning.checks import check_answer
from hrtml_core.reasoning.instructions import cost_from
from hrtml_core.reasoning.requests import AssignmentAnswer, RequestKind, Situation, StatusAnswer

ROLES: tuple[Chef, Chef] = ("robot", "human")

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
    chef: Chef | None = None
    note: str = ""


@dataclass
class Assignment:
    robot: Subtask | None
    human: Subtask | None
    instruction: str
    record: CallRecord | None = None


@dataclass
class Manager:
    reasoner: Reasoner
    robot: int = 0
    record: Callable[[CallRecord], None] = lambda r: None
    use_judge: bool = False
    """Also ask the backend to judge status (HRT-ML's way); disagreements are logged."""
    assigned: dict[str, int | None] = field(default_factory=lambda: {"robot": None,
                                                                      "human": None})
    planned: dict[str, int] = field(default_factory=lambda: {"robot": 0, "human": 0})
    disagreements: list[str] = field(default_factory=list)
    _best_cost: dict[str, int] = field(default_factory=dict)
    _progress_tick: dict[str, int] = field(default_factory=dict)

    def role(self, chef: int) -> Chef:
        return "robot" if chef == self.robot else "human"

    def index(self, role: str) -> int:
        return self.robot if role == "robot" else 1 - self.robot

    def reset(self) -> None:
        """A new graph: nobody has a subtask of it yet."""
        self.assigned = {"robot": None, "human": None}

    def free(self) -> tuple[Chef, ...]:
        return tuple(r for r in ROLES if self.assigned[r] is None)

    def human_stale(self, tick: int) -> bool:
        """The human has a subtask but has not moved toward it for a while."""
        return self.assigned["human"] is not None and \
            tick - self._progress_tick.get("human", tick) >= STALE_TICKS

    # ---------------------------------------------------------- assigning --
    def assign(self, graph: SubtaskGraph, situation: Situation) -> Assignment | None:
        """Ask for subtasks for the free chefs and apply the answer (waits for it)."""
        if self.prepare(graph, situation) is None:
            return None
        result = self.reasoner.call(RequestKind.ASSIGN, situation)
        return self.finish(graph, result, situation)

    def prepare(self, graph: SubtaskGraph, situation: Situation) -> Situation | None:
        """Fill the situation for an ASSIGN request; None when nobody needs a subtask."""
        free = self.free()
        if not free or not graph.ready():
            return None
        situation.graph = graph
        situation.free = free
        situation.assigned = dict(self.assigned)
        return situation

    def finish(self, graph: SubtaskGraph, result, situation: Situation) -> Assignment | None:
        """Apply an ASSIGN answer to the graph as it is now (it may have changed)."""
        self.record(result.record)
        answer = result.answer
        assert isinstance(answer, AssignmentAnswer)
        if answer.robot_subtask is None and self.assigned["robot"] is None \
                and self.human_stale(situation.state.timestep) and \
                self.reasoner.inline:
            # Keep the robot busy: the human is not doing its subtask, so it is free to take.
            self.release(graph, "human")
            situation.free = self.free()
            situation.assigned = dict(self.assigned)
            result = self.reasoner.call(RequestKind.ASSIGN, situation)
            self.record(result.record)
            answer = result.answer
        elif answer.robot_subtask is None and self.human_stale(situation.state.timestep):
            self.release(graph, "human")  # the next call may give it to the robot
        return self.apply_assignment(graph, answer, situation.state, situation.costs,
                                     result.record)

    def apply_assignment(self, graph: SubtaskGraph, answer: AssignmentAnswer,
                         state: KitchenState, costs, record: CallRecord | None = None,
                         ) -> Assignment | None:
        picks: dict[str, Subtask | None] = {"robot": None, "human": None}
        for role, sid in (("robot", answer.robot_subtask), ("human", answer.human_subtask)):
            if sid is None or self.assigned[role] is not None or sid not in graph:
                continue
            node = graph.get(sid)
            if node.status not in OPEN_STATUSES or node.assignee is not None:
                continue  # taken meanwhile (answers can arrive late)
            chef = state.chefs[self.index(role)]
            status = Status.EMERGENCY if node.status == Status.EMERGENCY else Status.EXECUTING
            graph.update(sid, status=status, assignee=role, running_time=0)
            self.assigned[role] = sid
            self.planned[role] = cost_from(node, chef.cell, costs) or 0
            self._best_cost[role] = self.planned[role]
            self._progress_tick[role] = state.timestep
            picks[role] = node
        if picks["robot"] is None and picks["human"] is None:
            return None
        return Assignment(picks["robot"], picks["human"],
                          answer.instruction if picks["human"] else "", record)

    def release(self, graph: SubtaskGraph, role: str, status: Status = Status.READY_TO_EXECUTE
                ) -> list[StatusChange]:
        """Take a chef's subtask back (failed, overdue, or the chef did something else)."""
        sid = self.assigned[role]
        self.assigned[role] = None
        if sid is None or sid not in graph:
            return []
        node = graph.get(sid)
        old = node.status
        if node.status == Status.SUCCESS:
            return []
        temporary = old == Status.EMERGENCY
        # Back to the pool: ready again once its parents are done (a temporary one stays urgent).
        graph.update(sid, assignee=None, running_time=0,
                     status=Status.EMERGENCY if temporary else Status.UNKNOWN)
        graph.refresh()
        changes = [StatusChange(sid, node.name, old.value, status.value, role)]
        return changes

    # --------------------------------------------------------- monitoring --
    def observe(self, graph: SubtaskGraph, events: list[Event], state: KitchenState,
                situation: Situation | None = None) -> list[StatusChange]:
        """Update statuses from one tick's events; returns what changed."""
        changes: list[StatusChange] = []
        done_by_events: list[int] = []
        judging = self.use_judge and situation is not None and any(
            e.chef is not None for e in events)
        before = (graph.copy(), dict(self.assigned)) if judging else None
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
            if event.kind == EventKind.ADDED_TO_POT:
                self._narrow_pot(graph, event.position, node.soup)
        for role in ROLES:
            sid = self.assigned[role]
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
                change = self.release(graph, role)
                for c in change:
                    c.note = "no longer possible with what the chef holds"
                changes += change
            elif node.running_time > overdue_limit(self.planned[role]):
                change = self.release(graph, role, Status.FAILURE)
                for c in change:
                    c.note = f"overdue after {node.running_time} ticks"
                changes += change
        if before is not None and situation is not None:
            self._judge(before[0], before[1], events, situation, done_by_events)
        return changes

    def _match(self, graph: SubtaskGraph, role: str, event: Event) -> Subtask | None:
        """The subtask this chef's event finishes: its own first, then any other open one."""
        mine = self.assigned[role]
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

    def _succeed(self, graph: SubtaskGraph, node: Subtask, role: str) -> list[StatusChange]:
        changes = [StatusChange(node.id, node.name, node.status.value, Status.SUCCESS.value,
                                role)]
        # Whoever was on it is free again; if the other chef had it, it loses it.
        for r in ROLES:
            if self.assigned[r] == node.id:
                self.assigned[r] = None
        mine = self.assigned[role]
        if mine is not None and mine != node.id:
            # The chef did another ready subtask than the one suggested: give that one back.
            changes += self.release(graph, role)
            changes[-1].note = f"did subtask {node.id} instead"
        # Out-of-order completion: unfinished parents of the same item are done too.
        for pid in node.parents:
            parent = graph.get(pid)
            if parent.status != Status.SUCCESS and parent.item == node.item and node.item:
                graph.mark(pid, Status.SUCCESS)
        for sid, old, new in graph.mark(node.id, Status.SUCCESS):
            if sid != node.id:
                changes.append(StatusChange(sid, graph.get(sid).name, old.value, new.value))
        return changes

    def _narrow_pot(self, graph: SubtaskGraph, pot: int | None, soup: int) -> None:
        """Once the first ingredient is in a pot, the rest of this soup uses that pot."""
        if pot is None:
            return
        for s in graph.subtasks:
            if s.status == Status.SUCCESS or pot not in s.targets or len(s.targets) < 2 \
                    or s.soup != soup:
                continue
            pots = [t for t in s.targets if graph.layout.positions[t].tile.value == "P"]
            if len(pots) > 1:
                s.targets = [t for t in s.targets if t == pot or
                             graph.layout.positions[t].tile.value != "P"]

    def _judge(self, graph: SubtaskGraph, assigned: dict[str, int | None], events: list[Event],
               situation: Situation, by_events: list[int]) -> None:
        """Ask the backend which subtasks the events finished, on the graph as it was before."""
        situation.graph = graph
        situation.events = events
        situation.assigned = assigned
        result = self.reasoner.call(RequestKind.JUDGE, situation)
        self.record(result.record)
        answer = result.answer
        assert isinstance(answer, StatusAnswer)
        if check_answer(RequestKind.JUDGE, answer, situation):
            return
        if sorted(answer.finished_subtask_ids) != sorted(by_events):
            self.disagreements.append(
                f"tick {situation.state.timestep}: judge says {answer.finished_subtask_ids}, "
                f"events say {by_events}")
