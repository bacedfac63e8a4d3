"""Short instructions for the human, in words, from a subtask and where the human is."""

from __future__ import annotations

from hrtml_core.graph.subtask import Subtask, TaskType
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.planning.costs import CostTable


def nearest_target(subtask: Subtask, cell: Cell, costs: CostTable) -> int | None:
    """The subtask's target that is cheapest to reach from `cell` (None if none reachable)."""
    best, best_cost = None, None
    for t in subtask.targets:
        c = costs.cell_cost(cell, t) if cell in costs.index else None
        if c is not None and (best_cost is None or c < best_cost):
            best, best_cost = t, c
    return best


def cost_from(subtask: Subtask, cell: Cell, costs: CostTable) -> int | None:
    """Actions to start the subtask from `cell` (None when unreachable)."""
    if subtask.task_type == TaskType.MOVING:
        return costs.distance(cell, tuple(subtask.destination)) if subtask.destination else None
    t = nearest_target(subtask, cell, costs)
    return None if t is None else costs.cell_cost(cell, t)


def _article(item: str) -> str:
    return "an" if item[0] in "aeiou" else "a"


def instruction(subtask: Subtask, layout: Layout, cell: Cell, costs: CostTable) -> str:
    """One sentence telling the human what to do and where."""
    if subtask.task_type == TaskType.MOVING:
        return f"Please move to {tuple(subtask.destination)}."
    target = nearest_target(subtask, cell, costs)
    if target is None:
        target = subtask.targets[0]
    pos = layout.position(target)
    where = f"the {pos.kind} at {pos.cell}"
    item = subtask.item or ""
    if subtask.task_type == TaskType.OPERATING:
        return f"Please start cooking the pot at {pos.cell}."
    if subtask.task_type == TaskType.GETTING:
        if item == "soup" and pos.is_pot:
            return f"Please take the soup from the pot at {pos.cell} with a dish."
        return f"Please get {_article(item)} {item} from {where}."
    if item == "soup" and pos.is_serving:
        return f"Please serve the soup at {pos.cell}."
    if pos.is_pot:
        return f"Please put the {item} in the pot at {pos.cell}."
    return f"Please put the {item} on {where}."
