"""Which subtask an event finishes: status monitoring from the kitchen's events.

HRT-ML asks an LLM to judge, after each interact, whether a subtask is done.
The kitchen's typed events make that exact: a pick-up of an onion at an onion
dispenser finishes a "Get onion" there, and so on. The LLM judge remains an
option for backends that want it (see `Manager`).
"""

from __future__ import annotations

from hrtml_core.graph.subtask import Subtask, TaskType
from hrtml_core.kitchen.layout import Cell
from hrtml_core.kitchen.state import Event, EventKind

_FINISHES: dict[TaskType, frozenset[EventKind]] = {
    TaskType.GETTING: frozenset({EventKind.PICKED, EventKind.PLATED}),
    TaskType.PUTTING: frozenset({EventKind.PLACED, EventKind.ADDED_TO_POT, EventKind.DELIVERED}),
    TaskType.OPERATING: frozenset({EventKind.STARTED_COOKING}),
}


def finishes(event: Event, subtask: Subtask) -> bool:
    """Whether this event completes this subtask (item and position must match)."""
    kinds = _FINISHES.get(subtask.task_type)
    if kinds is None or event.kind not in kinds or event.position not in subtask.targets:
        return False
    if subtask.task_type == TaskType.OPERATING:
        return True
    return event.item == subtask.item


def arrived(subtask: Subtask, cell: Cell) -> bool:
    """A MOVING subtask is done when its chef stands on the destination."""
    return subtask.task_type == TaskType.MOVING and subtask.destination is not None and \
        tuple(subtask.destination) == cell
