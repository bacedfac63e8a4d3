"""The robot agent: its subtask from the Manager, turned into a goal, turned into an action."""

from __future__ import annotations

from hrtml_core.framework.robot import Goal, RobotExecutor
from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import feasible
from hrtml_core.graph.subtask import OPEN_STATUSES, Subtask, TaskType
from hrtml_core.kitchen.actions import DIRECTIONS, step_cell
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.state import KitchenState
from hrtml_core.kitchen.usable import usable
from hrtml_core.planning.costs import cost_table
from hrtml_core.planning.protocol import Planner

STRAY_WAIT = 6
"""Ticks a chef holds an item for later while empty-handed work waits, before putting it down."""


class RobotAgent:
    """Executes the robot's subtask; puts a stray item down when it has nothing to do."""

    def __init__(self, layout: Layout, planner: Planner, chef: int, seed: int = 0,
                 role: str | None = None) -> None:
        self.layout = layout
        self.chef = chef
        self.role = role or ("robot" if chef == layout.robot else "human")
        self.executor = RobotExecutor(layout, planner, chef, seed=seed)
        self._subtask: int | None = None
        self._holding_idle = 0
        self.costs = cost_table(layout)
        self.blocking = blocking_cells(layout)
        self.parking = parking_cells(layout)

    def goal_for(self, subtask: Subtask, state: KitchenState) -> Goal:
        if subtask.task_type == TaskType.MOVING:
            return Goal(destination=tuple(subtask.destination), label=subtask.name)
        held = state.chefs[self.chef].held
        good = tuple(t for t in subtask.targets if usable(self.layout, t, held, state))
        # Nothing usable yet (e.g. the soup is still cooking): go there and wait.
        return Goal(targets=good or tuple(subtask.targets), label=subtask.name)

    def _stray_goal(self, state: KitchenState, graph: SubtaskGraph | None) -> Goal | None:
        """Holding something nothing wants now: put it on an empty counter.

        An item some waiting subtask will want is kept, unless the chef has stood
        holding it for `STRAY_WAIT` ticks while work that needs empty hands is open.
        """
        held = state.chefs[self.chef].held
        if held is None:
            self._holding_idle = 0
            return None
        self._holding_idle += 1
        if graph is not None:
            # Only work this chef may do counts: not what the other one prefers or does.
            mine = [s for s in graph.subtasks if s.preferred in (None, self.role)
                    and s.assignee in (None, self.role)]
            wanted_now = any(feasible(s, held, self.layout) for s in mine
                             if s.status in OPEN_STATUSES)
            wanted_later = any(feasible(s, held, self.layout) for s in mine
                               if s.status.value == "NOT_READY")
            hands_needed = any(s.status in OPEN_STATUSES and s.assignee is None
                               and feasible(s, None, self.layout) for s in mine)
            if wanted_now or (wanted_later and not (
                    hands_needed and self._holding_idle > STRAY_WAIT)):
                return None
        counters = tuple(p.id for p in self.layout.counters
                         if p.cell not in state.objects
                         and self.costs.cell_cost(state.chefs[self.chef].cell, p.id) is not None)
        return Goal(targets=counters, label="put down a stray item") if counters else None

    def _on_way(self, state: KitchenState, other_targets: tuple[int, ...]) -> set:
        """Cells on the other chef's shortest ways to its targets, and their doorsteps."""
        other = state.chefs[self.layout.seats.other(self.chef)].cell
        free = set(self.layout.free_cells)
        cells: set = set()
        for t in other_targets:
            target = self.layout.position(t).cell
            for d in DIRECTIONS:
                door = step_cell(target, d)
                total = self.costs.distance(other, door) if door in free else None
                if total is None:
                    continue
                cells.add(door)
                for c in free:  # distances are symmetric: one search from the door, not per c
                    a, b = self.costs.distance(other, c), self.costs.distance(door, c)
                    if a is not None and b is not None and a + b == total:
                        cells.add(c)
        return cells

    def _park_goal(self, state: KitchenState, other_targets: tuple[int, ...]) -> Goal | None:
        """Idle where the other chef needs to pass (a corridor, a doorstep): move off it.

        With the other chef's targets known, its way there is avoided too; when no
        cell is out of the way, the chef stays put rather than shuffle about.
        """
        me = state.chefs[self.chef].cell
        other = state.chefs[self.layout.seats.other(self.chef)].cell
        way = self._on_way(state, other_targets)
        if me not in self.blocking and me not in way:
            return None
        current = self.executor.goal
        if current is not None and current.label == "park out of the way" and \
                current.destination not in way and current.destination != other:
            return current
        free = frozenset(self.layout.free_cells)
        for cells in (*self.parking, free - self.blocking, free):
            options = [(d, -(self.costs.distance(other, c) or 0), c) for c in cells
                       if c not in (other, me) and c not in way
                       and (d := self.costs.distance(me, c)) is not None]
            if options:
                return Goal(destination=min(options)[2], label="park out of the way")
        return None

    def act(self, state: KitchenState, graph: SubtaskGraph | None,
            subtask_id: int | None, other_targets: tuple[int, ...] = ()) -> str:
        """One action for this tick; `other_targets`: where the other chef is heading."""
        goal = None
        if subtask_id is not None and graph is not None and subtask_id in graph:
            goal = self.goal_for(graph.get(subtask_id), state)
        elif subtask_id is None:
            goal = self._stray_goal(state, graph) or self._park_goal(state, other_targets)
        retry = self.executor.status in ("interacting", "arrived") and subtask_id == self._subtask
        if goal != self.executor.goal or retry:
            self.executor.set_goal(goal)
        self._subtask = subtask_id
        return self.executor.act(state)


def blocking_cells(layout: Layout) -> frozenset:
    """Cells where an idle chef is in the way: critical ones, and a station's only doorstep."""
    free = set(layout.free_cells)
    doorsteps = set()
    for p in layout.positions:
        if p.is_counter:
            continue
        access = [step_cell(p.cell, d) for d in DIRECTIONS if step_cell(p.cell, d) in free]
        if len(access) == 1:
            doorsteps.add(access[0])
    return frozenset(doorsteps | set(critical_cells(layout)))


def parking_cells(layout: Layout) -> tuple[frozenset, frozenset]:
    """Where to wait: (best: not blocking and next to no station, good: not blocking)."""
    blocking = blocking_cells(layout)
    stations = [p.cell for p in layout.positions if not p.is_counter]
    touching = {step_cell(s, d) for s in stations for d in DIRECTIONS}
    good = frozenset(c for c in layout.free_cells if c not in blocking)
    return frozenset(c for c in good if c not in touching), good
