"""Whether the two chefs can make the kitchen's soups at all: reachability of its stations.

A kitchen whose only pot is walled in, or whose chefs are shut in rooms that
share no counter, scores 0 whatever the team does. Both layout readers call
`check_solvable` after the grid and orders are valid, so such a file is
refused with the reason; a layout that is unsolvable on purpose says so
(`allow_unsolvable = true` in TOML, `load_layout(..., allow_unsolvable=True)`).

Each chef can walk over the floor region of its start. It can use the
interactable tiles next to that region. Items pass between two regions only
over a counter next to both (a hand-off counter), so with one region, or
two joined by such a counter, the team can use every tile either chef
touches; with two unjoined regions, one chef must make a soup alone.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.layout import Cell, Order, Tile

_STEPS = ((0, -1), (0, 1), (1, 0), (-1, 0))


def _region(terrain: Sequence[str], start: Cell) -> frozenset[Cell]:
    """The floor cells a chef starting at `start` can walk to."""
    seen = {start}
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in _STEPS:
            n = (x + dx, y + dy)
            if n not in seen and 0 <= n[1] < len(terrain) and 0 <= n[0] < len(terrain[n[1]]) \
                    and terrain[n[1]][n[0]] == Tile.FLOOR:
                seen.add(n)
                queue.append(n)
    return frozenset(seen)


def _touched(terrain: Sequence[str], region: frozenset[Cell]) -> dict[Cell, str]:
    """The interactable tiles next to a region, by cell."""
    out: dict[Cell, str] = {}
    for x, y in region:
        for dx, dy in _STEPS:
            nx, ny = x + dx, y + dy
            if 0 <= ny < len(terrain) and 0 <= nx < len(terrain[ny]):
                ch = terrain[ny][nx]
                if ch != Tile.FLOOR:
                    out[(nx, ny)] = ch
    return out


def _missing(kinds: set[str], order: Order) -> str | None:
    """The first station an order needs that is not among `kinds` ("an onion dispenser")."""
    needed = [Tile.dispenser_of(i) for i in dict.fromkeys(order.ingredients)]
    for tile in (*needed, Tile.POT, Tile.DISH, Tile.SERVING):
        if tile not in kinds:
            return ("an " if tile.kind[0] in "aeiou" else "a ") + tile.kind
    return None


def unsolvable_reason(terrain: Sequence[str], starts: tuple[Cell, Cell],
                      orders: Sequence[Order], order_mode: str) -> str | None:
    """Why the team cannot serve the layout's orders, or None when it can.

    Menu mode needs one order the team can make; queue mode needs all (the
    queue stops at the first it cannot).
    """
    regions = [_region(terrain, s) for s in starts]
    touched = [_touched(terrain, r) for r in regions]
    joined = regions[0] == regions[1] or any(
        ch == Tile.COUNTER and cell in touched[1] for cell, ch in touched[0].items())
    useful = {Tile.POT, Tile.ONION, Tile.TOMATO, Tile.DISH, Tile.SERVING}
    if not joined:
        for chef, (start, tiles) in enumerate(zip(starts, touched, strict=True)):
            if not useful & set(tiles.values()):
                return (f"chef {chef + 1} at {start} is walled off: it can reach no station "
                        "and shares no counter with the other chef")
    teams = [set(touched[0].values()) | set(touched[1].values())] if joined \
        else [set(t.values()) for t in touched]

    def reason(order: Order) -> str | None:
        gaps = [_missing(kinds, order) for kinds in teams]
        if None in gaps:
            return None
        if joined:
            return f"no chef can reach {gaps[0]}"
        return (f"the chefs share no counter, and neither can make it alone (chef 1 cannot "
                f"reach {gaps[0]}, chef 2 {gaps[1]})")

    problems = [(i, reason(o)) for i, o in enumerate(orders)]
    failing = [(i, r) for i, r in problems if r is not None]
    if not failing or (order_mode != "queue" and len(failing) < len(orders)):
        return None
    i, why = failing[0]
    what = "no order can be made" if len(failing) == len(orders) and len(orders) > 1 \
        else f"order {i + 1} ({orders[i].describe()}) cannot be made"
    return f"{what}: {why}"


def check_solvable(terrain: Sequence[str], starts: tuple[Cell, Cell], orders: Sequence[Order],
                   order_mode: str, source: str, line: int | None) -> None:
    """Refuse a layout whose orders the chefs cannot make (see `unsolvable_reason`)."""
    why = unsolvable_reason(terrain, starts, orders, order_mode)
    if why is not None:
        raise LayoutError(source, f"unsolvable kitchen: {why}", line,
                          "the stations an order needs next to a chef's floor, or "
                          "allow_unsolvable = true")
