"""The checks both layout formats end in, and where in the file a problem is.

The native TOML reader and the Overcooked-AI reader both hand their grid rows
and orders here, so that the same problem gets the same `LayoutError` (file,
line, problem, what was expected) whichever format it came in.
"""

from __future__ import annotations

from collections.abc import Sequence

from pydantic import ValidationError

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.layout import INGREDIENTS, MAX_GRID_SIDE, Cell, Order, Tile

GRID_CHARS = set(" XPOTDS12")


def validation_error(error: ValidationError, source: str, line: int | None,
                     what: str | None = None) -> LayoutError:
    """The first problem pydantic found, as a LayoutError naming the key, its value and
    what was expected ("cook_time is 'soon' (expected a valid integer)")."""
    first = error.errors()[0]
    loc = first["loc"]
    key = what or ".".join(str(p + 1) if isinstance(p, int) else str(p) for p in loc)
    msg = str(first["msg"])
    for prefix in ("Input should be ", "Value error, "):
        msg = msg.removeprefix(prefix)
    if first["type"] == "missing":
        return LayoutError(source, f"{key} is missing", line, "see docs/layout-format.md")
    if first["type"] == "extra_forbidden":
        return LayoutError(source, f"unknown key {key}", line, "see docs/layout-format.md")
    if first["type"] in ("value_error", "assertion_error"):
        return LayoutError(source, f"{key}: {msg}", line)
    if msg.startswith(("greater", "less")):
        msg = "a number " + msg
    msg = msg.replace("a valid integer", "an integer")
    shown = repr(first.get("input"))
    shown = shown if len(shown) <= 40 else shown[:37] + "..."
    return LayoutError(source, f"{key} is {shown}", line, msg)


def row_lines(text: str, rows: Sequence[str], after_line: int) -> list[int | None]:
    """1-based file line of each grid row: the next line at or after `after_line` holding it."""
    lines = text.splitlines()
    found: list[int | None] = []
    cursor = max(after_line - 1, 0)
    for row in rows:
        probe = row.strip()
        hit = None
        for i in range(cursor, len(lines)):
            if probe and probe in lines[i]:
                hit = i
                break
        if hit is None:
            found.append(None)
        else:
            found.append(hit + 1)
            cursor = hit + 1
    return found


def parse_grid(
    rows: Sequence[str], source: str, lines: Sequence[int | None]
) -> tuple[tuple[str, ...], tuple[Cell, Cell]]:
    """Validate grid rows; return the terrain (starts as floor) and the two starts."""
    if not rows:
        raise LayoutError(source, "the grid is empty", expected="rows of tile characters")
    width = len(rows[0])
    if width > MAX_GRID_SIDE or len(rows) > MAX_GRID_SIDE:
        raise LayoutError(source, f"the grid is {max(len(r) for r in rows)}x{len(rows)} cells",
                          lines[0] if lines else None,
                          f"at most {MAX_GRID_SIDE}x{MAX_GRID_SIDE}, the largest kitchen "
                          "hrtml plays")
    starts: dict[str, list[Cell]] = {"1": [], "2": []}
    for y, row in enumerate(rows):
        line = lines[y] if y < len(lines) else None
        if len(row) != width:
            raise LayoutError(
                source,
                f"ragged grid: row {y} is {len(row)} cells wide, row 0 is {width}",
                line,
                "every row the same width",
            )
        for x, ch in enumerate(row):
            if ch in "3456789":
                raise LayoutError(source, f"chef start {ch!r} at ({x}, {y}): hrtml kitchens have "
                                  "two chefs", line, "only the starts 1 and 2")
            if ch not in GRID_CHARS:
                raise LayoutError(source, f"unknown character {ch!r} at ({x}, {y})", line,
                                  "one of ' ', X, P, O, T, D, S, 1, 2")
            if ch in starts:
                starts[ch].append((x, y))
            on_border = y in (0, len(rows) - 1) or x in (0, width - 1)
            if on_border and ch in " 12":
                raise LayoutError(source, f"open border: cell ({x}, {y}) is floor", line,
                                  "counters or stations all around the edge")
    for digit, cells in starts.items():
        if len(cells) != 1:
            raise LayoutError(source, f"start {digit!r} appears {len(cells)} times",
                              lines[0] if lines else None, f"exactly one {digit!r} in the grid")
    terrain = tuple(row.replace("1", " ").replace("2", " ") for row in rows)
    kinds = set("".join(terrain))
    for tile in (Tile.POT, Tile.DISH, Tile.SERVING):
        if tile not in kinds:
            raise LayoutError(source, f"the kitchen has no {tile.kind}",
                              lines[0] if lines else None, f"at least one {tile.value!r}")
    if Tile.ONION not in kinds and Tile.TOMATO not in kinds:
        raise LayoutError(source, "the kitchen has no ingredient dispenser",
                          lines[0] if lines else None, "at least one 'O' or 'T'")
    return terrain, (starts["1"][0], starts["2"][0])


def check_orders(orders: Sequence[Order], terrain: Sequence[str], capacity: int, source: str,
                 order_lines: Sequence[int | None]) -> None:
    kinds = set("".join(terrain))
    seen: set[tuple[str, ...]] = set()
    for i, order in enumerate(orders):
        line = order_lines[i] if i < len(order_lines) else None
        if not order.ingredients:
            raise LayoutError(source, f"order {i + 1} has no ingredients", line,
                              "1 to 3 of onion, tomato")
        for ing in order.ingredients:
            if ing not in INGREDIENTS:
                raise LayoutError(source, f"order {i + 1}: unknown ingredient {ing!r}", line,
                                  "onion or tomato")
            if Tile.dispenser_of(ing) not in kinds:
                raise LayoutError(source, f"order {i + 1} needs {ing} but the grid has no "
                                  f"{ing} dispenser", line,
                                  f"a {Tile.dispenser_of(ing).value} in the grid")
        if len(order.ingredients) > capacity:
            raise LayoutError(source, f"order {i + 1} has {len(order.ingredients)} ingredients "
                              f"but a pot holds {capacity}", line,
                              f"at most {capacity} ingredients")
        if order.recipe in seen:
            raise LayoutError(source, f"order {i + 1} repeats the recipe {list(order.recipe)}",
                              line, "each recipe once")
        seen.add(order.recipe)
    if not orders:
        raise LayoutError(source, "the layout has no orders", None, "at least one [[orders]]")
