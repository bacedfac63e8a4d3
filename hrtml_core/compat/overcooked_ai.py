"""A stable adapter for tools written against Overcooked-AI.

    kitchen = load_layout(text_of_a_layout_file)
    state = kitchen.reset()
    result = kitchen.step(("up", "interact"))   # result.state, .reward, .events
    to_overcooked_dict(result.state)            # OvercookedState.to_dict()'s format

Unlike `hrtml_core.kitchen.Kitchen`, this object keeps the current state, as
Overcooked-AI's environment does. `to_overcooked_dict` gives the dict format
of Overcooked-AI 1.1.0 (`OvercookedState.to_dict()`), so trajectories can be
compared field by field.
"""

from __future__ import annotations

from typing import Any

from hrtml_core.kitchen.layout import Layout, recipe_key
from hrtml_core.kitchen.layout_overcooked import parse_overcooked
from hrtml_core.kitchen.rules import Kitchen as CoreKitchen
from hrtml_core.kitchen.state import Item, KitchenState, Soup, StepResult

__all__ = ["Kitchen", "load_layout", "to_overcooked_dict"]


class Kitchen:
    """A kitchen that holds its current state, Overcooked-AI style."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.core = CoreKitchen(layout)
        self.state: KitchenState = self.core.reset()

    def reset(self) -> KitchenState:
        self.state = self.core.reset()
        return self.state

    def step(self, joint_action: tuple[str, str]) -> StepResult:
        result = self.core.step(self.state, joint_action)
        self.state = result.state
        return result

    def to_overcooked_dict(self, state: KitchenState | None = None) -> dict[str, Any]:
        return to_overcooked_dict(state if state is not None else self.state)


def load_layout(text: str, name: str | None = None) -> Kitchen:
    """A kitchen from the text of an Overcooked-AI `.layout` file."""
    return Kitchen(parse_overcooked(text, source=f"<{name or 'overcooked layout'}>", name=name))


def _recipe_rank(recipe: tuple[str, ...]) -> int:
    """Overcooked-AI's integer encoding of a recipe, which orders its order lists."""
    onions, tomatoes = recipe.count("onion"), recipe.count("tomato")
    encoding = onions + 4 * tomatoes
    return (1 if onions and tomatoes else 0) * encoding * 16 + encoding


def _object_dict(item: Item, pos: list[int]) -> dict[str, Any]:
    if isinstance(item, str):
        return {"name": item, "position": pos}
    soup: Soup = item
    idle = soup.is_idle
    return {
        "name": "soup",
        "position": pos,
        "_ingredients": [{"name": i, "position": pos} for i in soup.ingredients],
        "cooking_tick": soup.cooking_tick,
        "is_cooking": soup.is_cooking,
        "is_ready": soup.is_ready,
        "is_idle": idle,
        "cook_time": -1 if idle else soup.cook_time,
        "_cooking_tick": soup.cooking_tick,
    }


def to_overcooked_dict(state: KitchenState) -> dict[str, Any]:
    """The state in `OvercookedState.to_dict()` form (lists for positions)."""
    players = []
    for chef in state.chefs:
        pos = list(chef.cell)
        held = _object_dict(chef.held, pos) if chef.held is not None else None
        players.append({"position": pos, "orientation": list(chef.facing), "held_object": held})
    objects = [_object_dict(item, list(cell)) for cell, item in state.objects.items()]
    ranked = sorted(state.orders, key=lambda o: _recipe_rank(recipe_key(o.ingredients)))
    return {
        "players": players,
        "objects": objects,
        "bonus_orders": [{"ingredients": list(o.recipe)} for o in ranked if o.bonus],
        "all_orders": [{"ingredients": list(o.recipe)} for o in ranked],
        "timestep": state.timestep,
    }
