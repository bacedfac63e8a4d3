"""Built-in planners: HRT-ML's greedy DFS and an optimal A*."""

from __future__ import annotations

from hrtml_plugins.planners.astar import AStarPlanner
from hrtml_plugins.planners.greedy_dfs import GreedyDFSPlanner

from hrtml_core.hookspecs import Register, hookimpl

__all__ = ["AStarPlanner", "GreedyDFSPlanner", "register_planners"]


@hookimpl
def register_planners(register: Register) -> None:
    register("astar", AStarPlanner)
    register("greedy-dfs", GreedyDFSPlanner)
