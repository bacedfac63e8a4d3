"""A layout's start state with objects placed: Overcooked-AI's `start_state` key.

Overcooked-AI layouts such as `tutorial_1` start mid-game: a soup already in a
pot, chefs facing a given way, maybe holding something. `parse_start_state`
reads that dict (`OvercookedState.to_dict()`'s format) into a `StartState`,
checked against the grid, and `Kitchen.reset` starts from it. Layouts without
one start as before: chefs on the grid's 1 and 2 facing up, nothing placed.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.actions import DIRECTIONS, Direction
from hrtml_core.kitchen.layout import INGREDIENTS, Cell, Tile
from hrtml_core.kitchen.state import Item, Soup

_ITEMS = ("onion", "tomato", "dish")


class StartState(NamedTuple):
    """Where the chefs start, which way they face, what they hold, what lies where."""

    starts: tuple[Cell, Cell]
    facings: tuple[Direction, Direction]
    held: tuple[Item | None, Item | None]
    objects: tuple[tuple[Cell, Item], ...]
    """Items on counters and soups in pots, in the file's order."""
    timestep: int = 0
    orders: tuple[tuple[str, ...], ...] | None = None
    """The state's `all_orders` recipes (they decide what scores), None when absent."""
    bonus: tuple[tuple[str, ...], ...] | None = None


def parse_start_state(raw: Any, terrain: tuple[str, ...], capacity: int,
                      cook_time: Any, source: str, line: int | None) -> StartState:
    """Check `raw` (an `OvercookedState.to_dict()`) against the grid; `cook_time(ingredients)`
    gives a cooking soup's cook time when the dict does not."""

    def fail(problem: str, expected: str) -> LayoutError:
        return LayoutError(source, f"start_state: {problem}", line, expected)

    def tile(cell: Cell) -> str | None:
        x, y = cell
        if 0 <= y < len(terrain) and 0 <= x < len(terrain[y]):
            return terrain[y][x]
        return None

    def cell_of(value: Any, what: str) -> Cell:
        if not (isinstance(value, list | tuple) and len(value) == 2
                and all(isinstance(v, int) for v in value)):
            raise fail(f"{what} position is {value!r}", "[x, y] with integers")
        return (value[0], value[1])

    def soup_of(obj: dict[str, Any], what: str) -> Soup:
        ingredients = tuple(i.get("name") if isinstance(i, dict) else i
                            for i in obj.get("_ingredients", obj.get("ingredients", [])))
        if any(i not in INGREDIENTS for i in ingredients):
            raise fail(f"{what} has ingredients {list(ingredients)}", "onion or tomato")
        if not 1 <= len(ingredients) <= capacity:
            raise fail(f"{what} has {len(ingredients)} ingredients", f"1 to {capacity}")
        tick = obj.get("_cooking_tick", obj.get("cooking_tick", -1))
        if not isinstance(tick, int) or tick < -1:
            raise fail(f"{what} has cooking tick {tick!r}", "-1 (idle) or a tick >= 0")
        if tick < 0:
            return Soup(ingredients)
        given = obj.get("cook_time")
        time = given if isinstance(given, int) and given >= 0 else cook_time(ingredients)
        if tick > time:
            raise fail(f"{what} has cooked {tick} of {time} ticks", "a cooking tick <= cook_time")
        return Soup(ingredients, tick, time)

    def item_of(obj: Any, what: str) -> Item:
        if not isinstance(obj, dict) or "name" not in obj:
            raise fail(f"{what} is {obj!r}", "an object dict with a 'name'")
        name = obj["name"]
        if name == "soup":
            return soup_of(obj, what)
        if name not in _ITEMS:
            raise fail(f"{what} is a {name!r}", "onion, tomato, dish or soup")
        return name

    if not isinstance(raw, dict):
        raise fail(f"a {type(raw).__name__}", "a dict like OvercookedState.to_dict()")
    players = raw.get("players")
    if not isinstance(players, list) or len(players) != 2:
        raise fail("'players' is not a list of two players", "two player dicts")
    starts: list[Cell] = []
    facings: list[Direction] = []
    held: list[Item | None] = []
    for k, player in enumerate(players):
        if not isinstance(player, dict):
            raise fail(f"player {k} is {player!r}", "a player dict")
        cell = cell_of(player.get("position"), f"player {k}")
        if tile(cell) != Tile.FLOOR:
            raise fail(f"player {k} starts on {cell}, which is not floor", "a floor cell")
        facing = tuple(player.get("orientation", (0, -1)))
        if facing not in DIRECTIONS:
            raise fail(f"player {k} faces {list(facing)}", "[0,-1], [0,1], [1,0] or [-1,0]")
        obj = player.get("held_object")
        held.append(None if obj is None else item_of(obj, f"player {k}'s held object"))
        starts.append(cell)
        facings.append(facing)  # type: ignore[arg-type]
    if starts[0] == starts[1]:
        raise fail(f"both players start on {starts[0]}", "two different cells")
    objects: list[tuple[Cell, Item]] = []
    seen: set[Cell] = set()
    for j, obj in enumerate(raw.get("objects") or []):
        what = f"object {j}"
        item = item_of(obj, what)
        cell = cell_of(obj.get("position"), what)
        under = tile(cell)
        if cell in seen:
            raise fail(f"two objects at {cell}", "one object per tile")
        if under == Tile.POT and not isinstance(item, Soup):
            raise fail(f"a {item} in the pot at {cell}", "only soups in pots")
        if under not in (Tile.POT, Tile.COUNTER):
            raise fail(f"{what} lies at {cell}, which is not a counter or pot",
                       "objects on counters and soups in pots")
        seen.add(cell)
        objects.append((cell, item))
    timestep = raw.get("timestep", 0)
    if not isinstance(timestep, int) or timestep < 0:
        raise fail(f"timestep is {timestep!r}", "an integer >= 0")

    def recipes(key: str) -> tuple[tuple[str, ...], ...] | None:
        if key not in raw:
            return None
        try:
            return tuple(tuple(o["ingredients"]) for o in raw[key])
        except (TypeError, KeyError):
            raise fail(f"{key} is malformed", 'a list of {"ingredients": [...]}') from None

    return StartState((starts[0], starts[1]), (facings[0], facings[1]), (held[0], held[1]),
                      tuple(objects), timestep, recipes("all_orders"), recipes("bonus_orders"))
