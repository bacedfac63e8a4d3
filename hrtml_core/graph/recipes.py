"""The standard subtask graph for a recipe, HRT-ML's six-step procedure.

For each ingredient: get it, put it in a pot; then start cooking; get a dish
(once cooking has started, so nobody stands holding a dish); plate the soup;
serve it. Every subtask lists all the positions where it can be done.
"""

from __future__ import annotations

from hrtml_core.graph.subtask import Subtask, TaskType
from hrtml_core.kitchen.layout import Layout, Order, Position


def _ids(positions: tuple[Position, ...]) -> list[int]:
    return [p.id for p in positions]


def standard_subtasks(layout: Layout, order: Order, start_id: int = 0) -> list[Subtask]:
    """A valid graph's subtasks for `order` in `layout`, ids from `start_id`."""
    dispensers = {item: _ids(layout.dispensers(item)) for item in ("onion", "tomato")}
    pots, dishes = _ids(layout.pots), _ids(layout.dish_dispensers)
    serving = _ids(layout.serving)
    out: list[Subtask] = []
    nid = start_id
    puts: list[int] = []
    for item in order.ingredients:
        out.append(Subtask(id=nid, name=f"Get {item}", task_type=TaskType.GETTING, item=item,
                           targets=dispensers[item]))
        out.append(Subtask(id=nid + 1, name=f"Put {item} in pot", task_type=TaskType.PUTTING,
                           item=item, targets=pots, parents=[nid]))
        puts.append(nid + 1)
        nid += 2
    cook, dish, plate, serve = nid, nid + 1, nid + 2, nid + 3
    out += [
        Subtask(id=cook, name="Start cooking", task_type=TaskType.OPERATING, targets=pots,
                parents=puts),
        Subtask(id=dish, name="Get dish", task_type=TaskType.GETTING, item="dish",
                targets=dishes, parents=[cook]),
        Subtask(id=plate, name="Get soup from pot", task_type=TaskType.GETTING, item="soup",
                targets=pots, parents=[cook, dish]),
        Subtask(id=serve, name="Serve soup", task_type=TaskType.PUTTING, item="soup",
                targets=serving, parents=[plate]),
    ]
    return out
