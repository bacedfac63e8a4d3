"""Whether a chef can do a subtask, and whether an event or an arrival finishes it.

Pure predicates on one subtask, shared by the Manager, the robot agent, the
simulated humans and the rules backend (which must not import the framework).

HRT-ML asks an LLM to judge, after each interact, whether a subtask is done.
The kitchen's typed events make that exact: a pick-up of an onion at an onion
dispenser finishes a "Get onion" there, and so on. The LLM judge remains an
option for backends that want it (see `Manager`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hrtml_core.graph.subtask import Status, Subtask, TaskType
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import Event, EventKind, Item, item_name

if TYPE_CHECKING:
    from hrtml_core.graph.graph import SubtaskGraph


def feasible(subtask: Subtask, held: Item | None, layout: Layout | None = None) -> bool:
    """Whether a chef holding `held` can do the subtask (HRT-ML's type constraints).

    A soup is taken from a pot with a dish, or from a counter with empty hands
    (the latter only when a layout is given and a target is a counter).
    """
    name = item_name(held)
    if subtask.task_type == TaskType.MOVING:
        return True
    if subtask.task_type == TaskType.OPERATING:
        return name is None
    if subtask.task_type == TaskType.PUTTING:
        return name == subtask.item
    # GETTING: empty hands, except a soup from a pot, which needs a dish.
    if subtask.item == "soup":
        if name == "dish":
            return True
        return name is None and layout is not None and any(
            layout.positions[t].is_counter for t in subtask.targets)
    return name is None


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


def leads_on(subtask: Subtask, graph: SubtaskGraph) -> bool:
    """Whether the step after `subtask` can start once it is done (no other parent of
    that step unfinished). A fetch that does not leaves the chef holding the item, idle,
    until something else happens (the pot it waits for is emptied, say)."""
    kids = [k for k in graph.subtasks if subtask.id in k.parents]
    return not kids or any(all(p == subtask.id or p not in graph or
                               graph.get(p).status == Status.SUCCESS for p in k.parents)
                           for k in kids)


def finish_parents_of_same_item(graph: SubtaskGraph, subtask: Subtask) -> None:
    """Mark done the unfinished parents of `subtask` that handle the same item: done out
    of order (the human put an onion in before its "get" counted), they are done too."""
    if not subtask.item:
        return
    for pid in subtask.parents:
        parent = graph.get(pid)
        if parent.status != Status.SUCCESS and parent.item == subtask.item:
            graph.mark(pid, Status.SUCCESS)
