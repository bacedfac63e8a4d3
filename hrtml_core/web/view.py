"""Kitchen, graph and dialogue as JSON for the page: one shape for live play and replay.

The page draws only what these functions give it, so a replayed trial looks
exactly like a live one.
"""

from __future__ import annotations

from typing import Any

from hrtml_core.kitchen.layout import Layout, Order, Tile
from hrtml_core.kitchen.state import Item, KitchenState, Soup

UPCOMING_ORDERS = 3
"""How many orders after the current one the page lists."""


def item_json(item: Item | None) -> dict[str, Any] | None:
    if item is None:
        return None
    if isinstance(item, str):
        return {"name": item}
    return {"name": "soup", "ingredients": list(item.ingredients),
            "cooking_tick": item.cooking_tick, "cook_time": item.cook_time,
            "ready": item.is_ready, "cooking": item.is_cooking}


def layout_json(layout: Layout) -> dict[str, Any]:
    """The static kitchen: terrain, tile ids and who is who (sent once per trial)."""
    return {"name": layout.name, "width": layout.width, "height": layout.height,
            "terrain": list(layout.terrain), "robot": layout.robot, "human": layout.human,
            "positions": [{"id": p.id, "x": p.x, "y": p.y, "tile": p.tile.value}
                          for p in layout.positions],
            "tick_seconds": layout.trial.tick_seconds}


def _order_json(order: Order) -> dict[str, Any]:
    return {"text": order.describe(), "ingredients": list(order.ingredients),
            "value": order.value}


def orders_json(layout: Layout, served: int) -> dict[str, Any]:
    """The current order and the next ones (queue mode), or the menu."""
    orders = layout.orders
    if not orders:
        return {"current": None, "next": []}
    if layout.rules.order_mode == "queue":
        seq = [orders[(served + k) % len(orders)] for k in range(UPCOMING_ORDERS + 1)]
        return {"current": _order_json(seq[0]), "next": [_order_json(o) for o in seq[1:]]}
    return {"current": _order_json(orders[0]), "next": [_order_json(o) for o in orders[1:]]}


def state_json(layout: Layout, state: KitchenState, *, score: int, ticks_total: int
               ) -> dict[str, Any]:
    """One tick of the kitchen: chefs, items, pots, orders, score and time left."""
    chefs = []
    for i, chef in enumerate(state.chefs):
        chefs.append({"x": chef.cell[0], "y": chef.cell[1], "facing": list(chef.facing),
                      "held": item_json(chef.held),
                      "role": "robot" if i == layout.robot else "human"})
    objects = [{"x": cell[0], "y": cell[1], "item": item_json(item),
                "in_pot": isinstance(item, Soup) and Tile(layout.tile(cell)).is_pot}
               for cell, item in state.objects.items()]
    left = max(0, ticks_total - state.timestep) * layout.trial.tick_seconds
    return {"tick": state.timestep, "ticks_total": ticks_total, "score": score,
            "served": state.served, "seconds_left": round(left, 2), "chefs": chefs,
            "objects": objects, "orders": orders_json(layout, state.served)}


def graph_json(graph: Any) -> dict[str, Any] | None:
    """The subtask graph (nodes with status and assignee, edges) or None before it exists."""
    if graph is None:
        return None
    data = graph.to_json()
    return {"order": data.get("order"), "soup": data.get("soup"),
            "nodes": [{k: n.get(k) for k in ("id", "name", "status", "assignee", "parents",
                                              "preferred", "notes", "soup")}
                      for n in data.get("nodes", [])],
            "edges": data.get("edges", [])}


def stored_graph_json(data: Any) -> dict[str, Any] | None:
    """A graph as the store keeps it (the to_json dict) in the page's shape."""
    if not isinstance(data, dict):
        return None

    class _Stored:
        def to_json(self) -> dict[str, Any]:
            return data

    return graph_json(_Stored())
