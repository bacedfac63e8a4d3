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
from hrtml_core.kitchen.layout import (
    MAX_COOK_TICKS,
    MAX_ORDER_BONUS,
    MAX_POINTS,
    MAX_TICK_SECONDS,
    MAX_TRIAL_SECONDS,
    MIN_TICK_SECONDS,
    CookTicks,
    Layout,
    Order,
    Points,
    Rules,
    Trial,
    recipe_key,
)
from hrtml_core.kitchen.layout_checks import check_orders, parse_grid, row_lines, validation_error
from hrtml_core.kitchen.layout_reach import check_solvable


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class _Chefs(_Strict):
    robot: Literal[1, 2] = 1


class _TrialTable(_Strict):
    seconds: float = Field(default=60.0, gt=0, le=MAX_TRIAL_SECONDS)
    tick_seconds: float = Field(default=0.25, ge=MIN_TICK_SECONDS, le=MAX_TICK_SECONDS)


class _RulesTable(_Strict):
    pot_capacity: int = Field(default=3, ge=1, le=3)
    cook_time: int = Field(default=20, ge=0, le=MAX_COOK_TICKS)
    ingredient_cook_times: dict[Literal["onion", "tomato"], CookTicks] | None = None
    soup_value: int = Field(default=20, ge=0, le=MAX_POINTS)
    ingredient_values: dict[Literal["onion", "tomato"], Points] | None = None
    order_bonus: int = Field(default=2, ge=0, le=MAX_ORDER_BONUS)
    partial_credit: bool = False
    order_mode: Literal["menu", "queue"] = "menu"


class _OrderTable(_Strict):
    ingredients: list[str]
    value: int | None = Field(default=None, ge=0, le=MAX_POINTS)
    cook_time: int | None = Field(default=None, ge=0, le=MAX_COOK_TICKS)
    bonus: bool = False


class _NativeFile(_Strict):
    name: str | None = None
    description: str = ""
    allow_unsolvable: bool = False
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


def parse_native(text: str, source: str = "<text>", name: str | None = None, *,
                 allow_unsolvable: bool = False) -> Layout:
    """Parse hrtml's TOML layout format (an unsolvable kitchen is refused unless allowed
    here or by the file's `allow_unsolvable = true`)."""
    try:
        raw = tomllib.loads(text)
    except (RecursionError, MemoryError):
        raise LayoutError(source, "nested too deeply to read", None,
                          "a TOML file (see docs/layout-format.md)") from None
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise LayoutError(source, f"not valid TOML: {exc}", int(m.group(1)) if m else None,
                          "a TOML file (see docs/layout-format.md)") from None
    try:
        data = _NativeFile.model_validate(raw)
    except ValidationError as exc:
        raise validation_error(exc, source, _key_line(text, exc.errors()[0]["loc"])) from None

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
        try:
            orders.append(Order(ingredients=tuple(o.ingredients), value=value, bonus=o.bonus))
        except ValidationError as exc:  # a sum of ingredient values over MAX_POINTS
            raise validation_error(exc, source, _key_line(text, ("orders", len(orders))),
                                   f"orders.{len(orders) + 1}.value") from None
        if o.cook_time is not None:
            recipe_times[recipe_key(o.ingredients)] = o.cook_time
    heads = [i + 1 for i, ln in enumerate(text.splitlines()) if ln.strip() == "[[orders]]"]
    check_orders(orders, terrain, r.pot_capacity, source, heads)
    if not (allow_unsolvable or data.allow_unsolvable):
        check_solvable(terrain, starts, orders, r.order_mode, source, grid_line)
    rules = Rules(
        pot_capacity=r.pot_capacity,
        cook_time=r.cook_time,
        ingredient_cook_times=dict(r.ingredient_cook_times) if r.ingredient_cook_times else None,
        recipe_cook_times=recipe_times,
        order_bonus=r.order_bonus,
        partial_credit=r.partial_credit,
        order_mode=r.order_mode,
    )
    try:
        trial = Trial(seconds=data.trial.seconds, tick_seconds=data.trial.tick_seconds)
    except ValidationError as exc:  # seconds and tick_seconds together: the tick count
        raise validation_error(exc, source, _key_line(text, ("trial",)), "[trial]") from None
    return Layout(
        name=data.name or name or Path(source).stem,
        terrain=terrain,
        starts=starts,
        orders=tuple(orders),
        rules=rules,
        trial=trial,
        robot=data.chefs.robot - 1,
        description=data.description,
        source=source,
    )
