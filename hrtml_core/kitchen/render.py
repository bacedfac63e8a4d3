"""ASCII pictures of layouts and states, for the terminal, logs and prompts.

Layout cells are four characters wide so that position ids fit, state cells three:

    layout:  "X4  " a counter with id 4, "x   " a critical floor cell, "1   " a start
    state:   "0>o" chef 0 facing right holding an onion, "Xd " a dish on a counter,
             "P2 " a pot with two ingredients, "P3~" cooking, "P3!" ready
"""

from __future__ import annotations

from collections.abc import Iterable

from hrtml_core.kitchen.actions import ARROW
from hrtml_core.kitchen.layout import Cell, Layout, Tile
from hrtml_core.kitchen.state import Item, KitchenState, Soup

_ITEM_CHAR = {"onion": "o", "tomato": "t", "dish": "d"}


def _item_char(item: Item) -> str:
    return _ITEM_CHAR[item] if isinstance(item, str) else "s"


def describe_item(item: Item | None) -> str:
    if item is None:
        return "nothing"
    if isinstance(item, str):
        return f"a {item}" if item != "onion" else "an onion"
    return f"a soup of {describe_soup(item)}"


def describe_soup(soup: Soup) -> str:
    parts = ", ".join(soup.ingredients) or "nothing"
    if soup.is_idle:
        status = "not cooking"
    elif soup.is_ready:
        status = "ready"
    else:
        status = f"cooking {soup.cooking_tick}/{soup.cook_time}"
    return f"{parts} ({status})"


def render_layout(layout: Layout, critical: Iterable[Cell] = ()) -> str:
    """The grid with position ids on interactable tiles and `x` on critical cells."""
    crit = set(critical)
    starts = {cell: str(i + 1) for i, cell in enumerate(layout.starts)}
    lines = ["    " + "".join(f"{x:<4}" for x in range(layout.width)).rstrip()]
    for y, row in enumerate(layout.terrain):
        cells = []
        for x, ch in enumerate(row):
            cell = (x, y)
            if cell in layout.position_at:
                cells.append(f"{ch}{layout.position_at[cell].id:<3}")
            elif cell in starts:
                cells.append(f"{starts[cell]}{'x' if cell in crit else ' '}  ")
            else:
                cells.append("x   " if cell in crit else "    ")
        lines.append(f"{y:>3} " + "".join(cells).rstrip())
    roles = {layout.robot: "robot", layout.human: "human"}
    lines.append("")
    lines.append("start 1: " + roles[0] + ", start 2: " + roles[1]
                 + ("; x: critical cell" if crit else ""))
    return "\n".join(lines)


def render_state(layout: Layout, state: KitchenState) -> str:
    """The grid with chefs, items and pots, then one line per chef and pot."""
    chefs = {chef.cell: i for i, chef in enumerate(state.chefs)}
    lines = []
    for y, row in enumerate(layout.terrain):
        cells = []
        for x, ch in enumerate(row):
            cell = (x, y)
            if cell in chefs:
                chef = state.chefs[chefs[cell]]
                held = _item_char(chef.held) if chef.held is not None else " "
                cells.append(f"{chefs[cell]}{ARROW[chef.facing]}{held}")
            elif cell in state.objects:
                item = state.objects[cell]
                if isinstance(item, Soup) and ch == Tile.POT:
                    mark = "!" if item.is_ready else "~" if item.is_cooking else " "
                    cells.append(f"P{len(item.ingredients)}{mark}")
                else:
                    cells.append(f"{ch}{_item_char(item)} ")
            else:
                cells.append(f"{ch}  ")
        lines.append("".join(cells).rstrip())
    lines.append(f"tick {state.timestep}, soups served {state.served}")
    roles = {layout.robot: "robot", layout.human: "human"}
    for i, chef in enumerate(state.chefs):
        lines.append(f"chef {i} ({roles[i]}) at {chef.cell} facing {ARROW[chef.facing]}, "
                     f"holding {describe_item(chef.held)}")
    for cell, item in state.objects.items():
        pos = layout.position_at[cell]
        what = describe_soup(item) if isinstance(item, Soup) else item
        lines.append(f"{pos.kind} {pos.id} at {cell}: {what}")
    return "\n".join(lines)
