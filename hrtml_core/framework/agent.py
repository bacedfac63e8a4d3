"""The robot agent: its subtask from the Manager, turned into a goal, turned into an action."""

from __future__ import annotations

from hrtml_core.framework.robot import Goal, RobotExecutor, usable
from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.subtask import OPEN_STATUSES, Subtask, TaskType
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.state import KitchenState
from hrtml_core.planning.protocol import Planner
from hrtml_core.reasoning.checks import feasible


class RobotAgent:
    """Executes the robot's subtask; puts a stray item down when it has nothing to do."""

    def __init__(self, layout: Layout, planner: Planner, chef: int) -> None:
        self.layout = layout
        self.chef = chef
        self.executor = RobotExecutor(layout, planner, chef)
        self._subtask: int | None = None

    def goal_for(self, subtask: Subtask, state: KitchenState) -> Goal:
        if subtask.task_type == TaskType.MOVING:
            return Goal(destination=tuple(subtask.destination), label=subtask.name)
        held = state.chefs[self.chef].held
        good = tuple(t for t in subtask.targets if usable(self.layout, t, held, state))
        # Nothing usable yet (e.g. the soup is still cooking): go there and wait.
        return Goal(targets=good or tuple(subtask.targets), label=subtask.name)

    def _stray_goal(self, state: KitchenState, graph: SubtaskGraph | None) -> Goal | None:
        """Holding something no open subtask wants: put it on an empty counter."""
        held = state.chefs[self.chef].held
        if held is None:
            return None
        if graph is not None and any(
            feasible(s, held, self.layout) for s in graph.subtasks
            if s.status in OPEN_STATUSES or s.status.value == "NOT_READY"
        ):
            return None
        counters = tuple(p.id for p in self.layout.positions
                         if p.tile.value == "X" and p.cell not in state.objects)
        return Goal(targets=counters, label="put down a stray item") if counters else None

    def act(self, state: KitchenState, graph: SubtaskGraph | None,
            subtask_id: int | None) -> str:
        """One action for this tick."""
        goal = None
        if subtask_id is not None and graph is not None and subtask_id in graph:
            goal = self.goal_for(graph.get(subtask_id), state)
        elif subtask_id is None:
            goal = self._stray_goal(state, graph)
        retry = self.executor.status in ("interacting", "arrived") and subtask_id == self._subtask
        if goal != self.executor.goal or retry:
            self.executor.set_goal(goal)
        self._subtask = subtask_id
        return self.executor.act(state)
