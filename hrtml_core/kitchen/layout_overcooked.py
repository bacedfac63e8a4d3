"""Reading Overcooked-AI's `.layout` files (a Python dict literal) with their settings.

Overcooked-AI layouts are read as they are, so its published layouts run
here unchanged, a `start_state` (objects placed, as in `tutorial_1`) included;
unknown keys are refused with the line they are on.
"""

from __future__ import annotations

import ast
import itertools
import re
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.layout import (
    INGREDIENTS,
    MAX_ORDER_BONUS,
    CookTicks,
    Layout,
    Order,
    Points,
    Rules,
    Tile,
    Trial,
    recipe_key,
)
from hrtml_core.kitchen.layout_checks import check_orders, parse_grid, row_lines, validation_error
from hrtml_core.kitchen.layout_reach import check_solvable
from hrtml_core.kitchen.start import parse_start_state

_OVERCOOKED_KEYS = {
    "grid", "start_all_orders", "start_bonus_orders", "rew_shaping_params", "onion_value",
    "tomato_value", "onion_time", "tomato_time", "cook_time", "delivery_reward",
    "recipe_values", "recipe_times", "num_items_for_soup", "order_bonus", "layout_name",
    "start_state",
}


_Int = Annotated[int, Field(strict=True)]  # Overcooked-AI's settings are ints: not "5", 1.5, True


class _OrderEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")
    ingredients: list[Literal["onion", "tomato"]]


class _OvercookedFile(BaseModel):
    """The types of an Overcooked-AI layout's keys (their names are checked before)."""

    model_config = ConfigDict(extra="allow", strict=True)

    grid: str
    start_all_orders: list[_OrderEntry] | None = None
    start_bonus_orders: list[_OrderEntry] | None = None
    rew_shaping_params: dict[str, Any] | None = None
    onion_value: Annotated[Points, Field(strict=True)] | None = None
    tomato_value: Annotated[Points, Field(strict=True)] | None = None
    onion_time: Annotated[CookTicks, Field(strict=True)] | None = None
    tomato_time: Annotated[CookTicks, Field(strict=True)] | None = None
    cook_time: Annotated[CookTicks, Field(strict=True)] | None = None
    delivery_reward: Annotated[Points, Field(strict=True)] | None = None
    recipe_values: list[Annotated[Points, Field(strict=True)]] | None = None
    recipe_times: list[Annotated[CookTicks, Field(strict=True)]] | None = None
    num_items_for_soup: Annotated[_Int, Field(ge=1, le=3)] = 3
    order_bonus: Annotated[_Int, Field(ge=0, le=MAX_ORDER_BONUS)] = 2
    layout_name: str | None = None


def all_recipes(capacity: int) -> list[tuple[str, ...]]:
    """Every soup a pot of this size can hold (Overcooked-AI's default menu)."""
    return [
        tuple(combo)
        for n in range(1, capacity + 1)
        for combo in itertools.combinations_with_replacement(INGREDIENTS, n)
    ]


def parse_overcooked(text: str, source: str = "<text>", name: str | None = None, *,
                     allow_unsolvable: bool = False) -> Layout:
    """Parse an Overcooked-AI `.layout` file (a Python dict literal) with its settings.

    Values and cook times follow Overcooked-AI's precedence: delivery_reward,
    recipe_values, onion_value + tomato_value, else 20 points; cook_time,
    recipe_times, onion_time + tomato_time, else 20 ticks. A trial is 400 ticks.
    """
    try:
        raw = ast.literal_eval(text)
    except (RecursionError, MemoryError):
        raise LayoutError(source, "nested too deeply to read", None,
                          "an Overcooked-AI layout dict") from None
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
        if key not in _OVERCOOKED_KEYS:
            raise LayoutError(source, f"unknown key {key!r}", line_of(str(key)),
                              "one of " + ", ".join(sorted(_OVERCOOKED_KEYS)))
    if not isinstance(raw.get("grid"), str):
        raise LayoutError(source, "no 'grid' string", line_of("grid"), "a 'grid' key")
    try:
        data = _OvercookedFile.model_validate(raw)
    except ValidationError as exc:
        key = str(exc.errors()[0]["loc"][0])
        raise validation_error(exc, source, line_of(key)) from None
    rows = [row.strip() for row in data.grid.split("\n")]
    terrain, starts = parse_grid(rows, source, row_lines(text, rows, line_of("grid") or 1))
    capacity = data.num_items_for_soup

    def recipes_of(key: str) -> list[tuple[str, ...]]:
        return [tuple(o.ingredients) for o in getattr(data, key) or []]

    menu = recipes_of("start_all_orders")
    if not menu:
        menu = [r for r in all_recipes(capacity) if all(
            Tile.dispenser_of(i) in "".join(terrain) for i in r)] or all_recipes(
                capacity)
    bonus = {recipe_key(r) for r in recipes_of("start_bonus_orders")}
    if not bonus <= {recipe_key(r) for r in menu}:
        raise LayoutError(source, "a bonus order is not among start_all_orders",
                          line_of("start_bonus_orders"), "bonus orders taken from the menu")

    def per_recipe(key: str) -> dict[tuple[str, ...], int]:
        values = getattr(data, key)
        if values is None:
            return {}
        if len(values) != len(menu):
            raise LayoutError(source, f"{key} has {len(values)} entries for {len(menu)} orders",
                              line_of(key), "one entry per order in start_all_orders")
        return {recipe_key(r): v for r, v in zip(menu, values, strict=True)}

    recipe_values = per_recipe("recipe_values")
    recipe_times = per_recipe("recipe_times")
    onion_v, tomato_v = data.onion_value, data.tomato_value
    per_ingredient_value = {"onion": onion_v, "tomato": tomato_v} if onion_v and tomato_v else None

    def value_of(recipe: tuple[str, ...]) -> int:
        if data.delivery_reward:
            return data.delivery_reward
        if recipe_key(recipe) in recipe_values:
            return recipe_values[recipe_key(recipe)]
        if per_ingredient_value:
            return sum(per_ingredient_value[i] for i in recipe)
        return 20

    onion_t, tomato_t = data.onion_time, data.tomato_time
    rules = Rules(
        pot_capacity=capacity,
        cook_time=data.cook_time or 20,
        ingredient_cook_times={"onion": onion_t, "tomato": tomato_t}
        if onion_t and tomato_t else None,
        recipe_cook_times=recipe_times,
        order_bonus=data.order_bonus,
        partial_credit=False,
        order_mode="menu",
    )
    start = None
    orders_line = line_of("start_all_orders")
    if "start_state" in raw:
        # The state's own orders decide what scores (Overcooked-AI reads state.all_orders).
        orders_line = line_of("start_state")
        start = parse_start_state(raw["start_state"], terrain, capacity, rules.soup_cook_time,
                                  source, orders_line)
        starts = start.starts
        if start.orders:
            menu = list(start.orders)
        if start.bonus is not None:
            bonus = {recipe_key(r) for r in start.bonus}
    try:
        orders = [Order(ingredients=tuple(r), value=value_of(r), bonus=recipe_key(r) in bonus)
                  for r in menu]
    except ValidationError as exc:  # a sum of ingredient values over MAX_POINTS
        raise validation_error(exc, source, line_of("onion_value"), "order value") from None
    check_orders(orders, terrain, capacity, source, [orders_line] * len(orders))
    if not allow_unsolvable:
        check_solvable(terrain, starts, orders, "menu", source, line_of("grid"))
    return Layout(
        name=name or data.layout_name or Path(source).stem,
        terrain=terrain,
        starts=starts,
        orders=tuple(orders),
        rules=rules,
        trial=Trial(seconds=100.0, tick_seconds=0.25),
        robot=0,
        source=source,
        start=start,
    )
