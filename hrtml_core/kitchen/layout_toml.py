"""Reading hrtml's own layout format, TOML (see docs/layout-format.md).

The file is checked in two passes: pydantic models of its tables (unknown
keys, wrong types), then `layout_checks` on the grid and orders; errors point
at the TOML line of the offending key.
"""

from __future__ import annotations

import re
import textwrap
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.layout import Layout, Order, Rules, Trial, recipe_key
from hrtml_core.kitchen.layout_checks import check_orders, parse_grid, row_lines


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
    terrain, starts = parse_grid(rows, source, row_lines(text, rows, grid_line))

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
