"""Planning: paths and action costs for a chef to reach an interactable tile."""

from hrtml_core.planning.costs import CostTable, build_cost_table, clear_cache, cost_table
from hrtml_core.planning.motion import faces, move, replay_moves
from hrtml_core.planning.protocol import Plan, Planner

__all__ = [
    "CostTable",
    "Plan",
    "Planner",
    "build_cost_table",
    "clear_cache",
    "cost_table",
    "faces",
    "move",
    "replay_moves",
]
