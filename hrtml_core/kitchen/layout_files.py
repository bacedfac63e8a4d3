"""Reading layout files: hrtml's TOML and Overcooked-AI's `.layout` dict literals.

Both end in the same validation, whose errors name the file, the line, the
problem and what was expected (see docs/layout-format.md).
"""

from __future__ import annotations

import ast
import itertools
import re
import textwrap
import tomllib
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.layout import INGREDIENTS, Cell, Layout, Order, Rules, Trial, recipe_key

GRID_CHARS = set(" XPOTDS12")
_BUILTIN_PACKAGE = "hrtml_core.layouts"


# ---------------------------------------------------------------- grid ----

def _row_lines(text: str, rows: Sequence[str], after_line: int) -> list[int | None]:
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
    for ch, what in (("P", "pot"), ("D", "dish dispenser"), ("S", "serving window")):
        if ch not in kinds:
            raise LayoutError(source, f"the kitchen has no {what}", lines[0] if lines else None,
                              f"at least one {ch!r}")
    if "O" not in kinds and "T" not in kinds:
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
            if {"onion": "O", "tomato": "T"}[ing] not in kinds:
                raise LayoutError(source, f"order {i + 1} needs {ing} but the grid has no "
                                  f"{ing} dispenser", line,
                                  f"a {'O' if ing == 'onion' else 'T'} in the grid")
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


# -------------------------------------------------------------- native ----

class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _Chefs(_Strict):
    robot: Literal[1, 2] = 1


class _TrialTable(_Strict):
    seconds: float = Field(default=60.0, gt=0)
    tick_seconds: float = Field(default=0.25, gt=0)


class _RulesTable(_Strict):
    pot_capacity: int = Field(default=3, ge=1, le=3)
    cook_time: int = Field(default=20, ge=0)
    ingredient_cook_times: dict[Literal["onion", "tomato"], int] | None = None
    soup_value: int = Field(default=20, ge=0)
    ingredient_values: dict[Literal["onion", "tomato"], int] | None = None
    order_bonus: int = Field(default=2, ge=0)
    partial_credit: bool = False
    order_mode: Literal["menu", "queue"] = "menu"


class _OrderTable(_Strict):
    ingredients: list[str]
    value: int | None = Field(default=None, ge=0)
    cook_time: int | None = Field(default=None, ge=0)
    bonus: bool = False


class _NativeFile(_Strict):
    name: str | None = None
    description: str = ""
    grid: str | list[str]
    chefs: _Chefs = _Chefs()
    trial: _TrialTable = _TrialTable()
    rules: _RulesTable = _RulesTable()
    orders: list[_OrderTable] = Field(default_factory=list)


def _key_line(text: str, loc: Sequence[Any]) -> int | None:
    """Best-effort 1-based line of a TOML key path such as ('orders', 1, 'value')."""
    lines = text.splitlines()
    start = 0
    if loc and loc[0] == "orders":
        heads = [i for i, ln in enumerate(lines) if ln.strip() == "[[orders]]"]
        if len(loc) > 1 and isinstance(loc[1], int) and loc[1] < len(heads):
            start = heads[loc[1]]
            loc = loc[2:]
        elif heads:
            return heads[0] + 1
    elif loc and loc[0] in ("chefs", "trial", "rules"):
        for i, ln in enumerate(lines):
            if ln.strip() == f"[{loc[0]}]":
                start = i
                break
        loc = loc[1:]
    keys = [k for k in loc if isinstance(k, str)]
    if not keys:
        return start + 1 if start else None
    pat = re.compile(rf"^\s*{re.escape(keys[0])}\s*=")
    for i in range(start, len(lines)):
        if pat.match(lines[i]):
            return i + 1
    return start + 1 if start else None


def parse_native(text: str, source: str = "<text>", name: str | None = None) -> Layout:
    """Parse hrtml's TOML layout format."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise LayoutError(source, f"not valid TOML: {exc}", int(m.group(1)) if m else None,
                          "a TOML file (see docs/layout-format.md)") from None
    try:
        data = _NativeFile.model_validate(raw)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = err["loc"]
        path = ".".join(str(p + 1) if isinstance(p, int) else str(p) for p in loc)
        raise LayoutError(source, f"{path}: {err['msg']}", _key_line(text, loc),
                          "see docs/layout-format.md") from None

    grid_line = _key_line(text, ("grid",)) or 1
    if isinstance(data.grid, str):
        rows = [r.rstrip() for r in textwrap.dedent(data.grid).split("\n")]
        while rows and not rows[0].strip():
            rows.pop(0)
        while rows and not rows[-1].strip():
            rows.pop()
    else:
        rows = [r.rstrip() for r in data.grid]
    terrain, starts = parse_grid(rows, source, _row_lines(text, rows, grid_line))

    r = data.rules
    orders: list[Order] = []
    recipe_times: dict[tuple[str, ...], int] = {}
    for o in data.orders:
        if o.value is not None:
            value = o.value
        elif r.ingredient_values:
            value = sum(r.ingredient_values.get(i, 0) for i in o.ingredients)
        else:
            value = r.soup_value
        orders.append(Order(ingredients=tuple(o.ingredients), value=value, bonus=o.bonus))
        if o.cook_time is not None:
            recipe_times[recipe_key(o.ingredients)] = o.cook_time
    heads = [i + 1 for i, ln in enumerate(text.splitlines()) if ln.strip() == "[[orders]]"]
    check_orders(orders, terrain, r.pot_capacity, source, heads)
    rules = Rules(
        pot_capacity=r.pot_capacity,
        cook_time=r.cook_time,
        ingredient_cook_times=dict(r.ingredient_cook_times) if r.ingredient_cook_times else None,
        recipe_cook_times=recipe_times,
        order_bonus=r.order_bonus,
        partial_credit=r.partial_credit,
        order_mode=r.order_mode,
    )
    return Layout(
        name=data.name or name or Path(source).stem,
        terrain=terrain,
        starts=starts,
        orders=tuple(orders),
        rules=rules,
        trial=Trial(seconds=data.trial.seconds, tick_seconds=data.trial.tick_seconds),
        robot=data.chefs.robot - 1,
        description=data.description,
        source=source,
    )


# ---------------------------------------------------------- overcooked ----

_OVERCOOKED_KEYS = {
    "grid", "start_all_orders", "start_bonus_orders", "rew_shaping_params", "onion_value",
    "tomato_value", "onion_time", "tomato_time", "cook_time", "delivery_reward",
    "recipe_values", "recipe_times", "num_items_for_soup", "order_bonus", "layout_name",
}


def all_recipes(capacity: int) -> list[tuple[str, ...]]:
    """Every soup a pot of this size can hold (Overcooked-AI's default menu)."""
    return [
        tuple(combo)
        for n in range(1, capacity + 1)
        for combo in itertools.combinations_with_replacement(INGREDIENTS, n)
    ]


def parse_overcooked(text: str, source: str = "<text>", name: str | None = None) -> Layout:
    """Parse an Overcooked-AI `.layout` file (a Python dict literal) with its settings.

    Values and cook times follow Overcooked-AI's precedence: delivery_reward,
    recipe_values, onion_value + tomato_value, else 20 points; cook_time,
    recipe_times, onion_time + tomato_time, else 20 ticks. A trial is 400 ticks.
    """
    try:
        raw = ast.literal_eval(text)
    except SyntaxError as exc:
        raise LayoutError(source, f"not a Python dict literal: {exc.msg}", exc.lineno,
                          "an Overcooked-AI layout dict") from None
    except ValueError as exc:
        raise LayoutError(source, f"not a plain dict literal: {exc}", None,
                          "only literals (strings, numbers, lists, dicts, None)") from None
    if not isinstance(raw, dict):
        raise LayoutError(source, f"the file holds a {type(raw).__name__}", 1,
                          "an Overcooked-AI layout dict")

    def line_of(key: str) -> int | None:
        m = re.search(rf"""["']{re.escape(key)}["']\s*:""", text)
        return text[: m.start()].count("\n") + 1 if m else None

    for key in raw:
        if key == "start_state":
            raise LayoutError(source, "'start_state' is not supported", line_of(key),
                              "layouts that start empty")
        if key not in _OVERCOOKED_KEYS:
            raise LayoutError(source, f"unknown key {key!r}", line_of(str(key)),
                              "one of " + ", ".join(sorted(_OVERCOOKED_KEYS)))
    grid = raw.get("grid")
    if not isinstance(grid, str):
        raise LayoutError(source, "no 'grid' string", line_of("grid"), "a 'grid' key")
    rows = [row.strip() for row in grid.split("\n")]
    terrain, starts = parse_grid(rows, source, _row_lines(text, rows, line_of("grid") or 1))

    capacity = raw.get("num_items_for_soup", 3)
    if not isinstance(capacity, int) or not 1 <= capacity <= 3:
        raise LayoutError(source, f"num_items_for_soup is {capacity!r}",
                          line_of("num_items_for_soup"), "1, 2 or 3")

    def recipes_of(key: str) -> list[tuple[str, ...]]:
        value = raw.get(key) or []
        try:
            return [tuple(o["ingredients"]) for o in value]
        except (TypeError, KeyError):
            raise LayoutError(source, f"{key} is malformed", line_of(key),
                              'a list of {"ingredients": [...]}') from None

    menu = recipes_of("start_all_orders")
    if not menu:
        menu = [r for r in all_recipes(capacity) if all(
            {"onion": "O", "tomato": "T"}[i] in "".join(terrain) for i in r)] or all_recipes(
                capacity)
    bonus = {recipe_key(r) for r in recipes_of("start_bonus_orders")}
    if not bonus <= {recipe_key(r) for r in menu}:
        raise LayoutError(source, "a bonus order is not among start_all_orders",
                          line_of("start_bonus_orders"), "bonus orders taken from the menu")

    def per_recipe(key: str) -> dict[tuple[str, ...], int]:
        values = raw.get(key)
        if values is None:
            return {}
        if len(values) != len(menu):
            raise LayoutError(source, f"{key} has {len(values)} entries for {len(menu)} orders",
                              line_of(key), "one entry per order in start_all_orders")
        return {recipe_key(r): v for r, v in zip(menu, values, strict=True)}

    recipe_values = per_recipe("recipe_values")
    recipe_times = per_recipe("recipe_times")
    onion_v, tomato_v = raw.get("onion_value"), raw.get("tomato_value")
    per_ingredient_value = {"onion": onion_v, "tomato": tomato_v} if onion_v and tomato_v else None

    def value_of(recipe: tuple[str, ...]) -> int:
        if raw.get("delivery_reward"):
            return raw["delivery_reward"]
        if recipe_key(recipe) in recipe_values:
            return recipe_values[recipe_key(recipe)]
        if per_ingredient_value:
            return sum(per_ingredient_value[i] for i in recipe)
        return 20

    orders = [Order(ingredients=tuple(r), value=value_of(r), bonus=recipe_key(r) in bonus)
              for r in menu]
    check_orders(orders, terrain, capacity, source,
                 [line_of("start_all_orders")] * len(orders))
    onion_t, tomato_t = raw.get("onion_time"), raw.get("tomato_time")
    rules = Rules(
        pot_capacity=capacity,
        cook_time=raw.get("cook_time") or 20,
        ingredient_cook_times={"onion": onion_t, "tomato": tomato_t}
        if onion_t and tomato_t else None,
        recipe_cook_times=recipe_times,
        order_bonus=raw.get("order_bonus", 2),
        partial_credit=False,
        order_mode="menu",
    )
    return Layout(
        name=name or str(raw.get("layout_name") or Path(source).stem),
        terrain=terrain,
        starts=starts,
        orders=tuple(orders),
        rules=rules,
        trial=Trial(seconds=100.0, tick_seconds=0.25),
        robot=0,
        source=source,
    )


# ------------------------------------------------------------- loading ----

def builtin_layout_names() -> list[str]:
    """Names of the layouts that ship with hrtml."""
    folder = resources.files(_BUILTIN_PACKAGE)
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def parse_layout(text: str, source: str, name: str | None = None) -> Layout:
    """Parse layout text, choosing the format from the source's suffix."""
    if source.endswith(".layout"):
        return parse_overcooked(text, source, name)
    return parse_native(text, source, name)


def load_layout(name_or_path: str | Path) -> Layout:
    """A built-in layout by name, or a `.toml` / `.layout` file by path."""
    text_name = str(name_or_path)
    if text_name in builtin_layout_names():
        res = resources.files(_BUILTIN_PACKAGE) / f"{text_name}.toml"
        return parse_native(res.read_text(encoding="utf-8"), f"{text_name}.toml", text_name)
    path = Path(name_or_path)
    if not path.is_file():
        raise LayoutError(text_name, "no such layout",
                          expected="a built-in name (" + ", ".join(builtin_layout_names())
                          + ") or a path to a .toml or .layout file")
    if path.suffix not in (".toml", ".layout"):
        raise LayoutError(str(path), f"unknown layout format {path.suffix!r}",
                          expected="a .toml (hrtml) or .layout (Overcooked-AI) file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise LayoutError(str(path), f"cannot read the file: {exc}") from None
    return parse_layout(text, str(path))
