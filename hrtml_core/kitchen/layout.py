"""The parsed, validated, immutable kitchen layout.

A `Layout` is what every other layer reads: the terrain grid, the two chefs'
starts and roles, the recipe book (orders, values, cook times) and the trial
clock. Interactable tiles get stable integer *position ids* (row-major order
over the grid), which prompts and subtask graphs use to name places.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from typing import TYPE_CHECKING, Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from hrtml_core.kitchen.seats import Seats

if TYPE_CHECKING:
    from hrtml_core.kitchen.start import StartState

Cell = tuple[int, int]
"""A grid cell as (x, y): x to the right, y down, (0, 0) the top-left corner."""

INGREDIENTS: tuple[str, ...] = ("onion", "tomato")

# Bounds of a layout's settings (docs/layout-format.md): beyond them a kitchen is a
# typo or an attack (a trial of 1e308 s, ticks of 1e-300 s), not an experiment.
MAX_POINTS = 1_000_000
"""Most points an order (or one ingredient of it) may be worth."""
MAX_COOK_TICKS = 10_000
"""Longest cook time, in ticks."""
MAX_ORDER_BONUS = 100
"""Largest bonus multiplier."""
MAX_TRIAL_SECONDS = 3600.0
"""Longest trial: one hour."""
MIN_TICK_SECONDS = 0.01
MAX_TICK_SECONDS = 10.0
MAX_GRID_SIDE = 100
"""Widest and tallest grid, in cells (the per-tick work grows with the kitchen's size:
bench/layout_size.py measures it)."""
MAX_TICKS = 100_000
"""Most ticks a trial may have (seconds / tick_seconds)."""


class Tile(StrEnum):
    """Terrain characters, as in Overcooked-AI's grids.

    Code asks a tile what it is (`is_pot`, `dispenses`, ...) rather than
    comparing its letter. A Tile is a `str`, equal to its letter.
    """

    FLOOR = " "
    COUNTER = "X"
    POT = "P"
    ONION = "O"
    TOMATO = "T"
    DISH = "D"
    SERVING = "S"

    @property
    def kind(self) -> str:
        """Readable tile name ("counter", "pot", "onion dispenser", ..., "floor")."""
        return TILE_NAMES.get(self, "floor")

    @property
    def is_counter(self) -> bool:
        return self is Tile.COUNTER

    @property
    def is_pot(self) -> bool:
        return self is Tile.POT

    @property
    def is_serving(self) -> bool:
        """Whether this is a serving window."""
        return self is Tile.SERVING

    @property
    def is_dispenser(self) -> bool:
        """Whether this hands out an item (onion, tomato or dish dispenser)."""
        return self in _DISPENSES

    @property
    def dispenses(self) -> str | None:
        """The item this dispenser hands out ("onion", "tomato", "dish"), else None."""
        return _DISPENSES.get(self)

    @classmethod
    def dispenser_of(cls, item: str) -> Tile:
        """The dispenser tile of an item ("onion", "tomato" or "dish"); KeyError otherwise."""
        return _DISPENSER_OF[item]


_DISPENSES: dict[Tile, str] = {Tile.ONION: "onion", Tile.TOMATO: "tomato", Tile.DISH: "dish"}
_DISPENSER_OF: dict[str, Tile] = {item: tile for tile, item in _DISPENSES.items()}
INTERACTABLE: frozenset[str] = frozenset(t for t in Tile if t is not Tile.FLOOR)
TILE_NAMES: dict[str, str] = {
    Tile.COUNTER: "counter",
    Tile.POT: "pot",
    Tile.ONION: "onion dispenser",
    Tile.TOMATO: "tomato dispenser",
    Tile.DISH: "dish dispenser",
    Tile.SERVING: "serving window",
}
"""Readable names of the interactable tiles (keys are Tiles, equal to their letters)."""


class Position(BaseModel):
    """One interactable tile and its stable id; its predicates are its Tile's."""

    model_config = ConfigDict(frozen=True)

    id: int
    x: int
    y: int
    tile: Tile

    @property
    def cell(self) -> Cell:
        return (self.x, self.y)

    @property
    def kind(self) -> str:
        """Readable tile name ("counter", "pot", ...)."""
        return self.tile.kind

    @property
    def is_counter(self) -> bool:
        return self.tile.is_counter

    @property
    def is_pot(self) -> bool:
        return self.tile.is_pot

    @property
    def is_serving(self) -> bool:
        """Whether this is a serving window."""
        return self.tile.is_serving

    @property
    def is_dispenser(self) -> bool:
        """Whether this is an onion, tomato or dish dispenser."""
        return self.tile.is_dispenser

    @property
    def dispenses(self) -> str | None:
        """The item this dispenser hands out ("onion", "tomato", "dish"), else None."""
        return self.tile.dispenses


def recipe_key(ingredients: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """A recipe is a multiset of ingredients: keep it as a sorted tuple."""
    return tuple(sorted(ingredients))


class Order(BaseModel):
    """A recipe on the menu, with the points it is worth when served."""

    model_config = ConfigDict(frozen=True)

    ingredients: tuple[str, ...]
    value: int = Field(ge=0, le=MAX_POINTS)
    bonus: bool = False

    @property
    def recipe(self) -> tuple[str, ...]:
        return recipe_key(self.ingredients)

    def describe(self) -> str:
        counts = Counter(self.ingredients)
        plural = {"onion": "onions", "tomato": "tomatoes"}
        parts = [f"{n} {plural.get(name, name) if n > 1 else name}"
                 for name, n in sorted(counts.items())]
        return " + ".join(parts)


CookTicks = Annotated[int, Field(ge=0, le=MAX_COOK_TICKS)]
Points = Annotated[int, Field(ge=0, le=MAX_POINTS)]


class Rules(BaseModel):
    """Scoring and cooking settings.

    Cook time of a soup: `recipe_cook_times` for a listed recipe, else
    `ingredient_cook_times` summed over its ingredients, else `cook_time`
    (Overcooked-AI's precedence, which decides cook times of soups that are
    on no order too).
    """

    model_config = ConfigDict(frozen=True)

    pot_capacity: int = Field(default=3, ge=1, le=3)
    cook_time: int = Field(default=20, ge=0, le=MAX_COOK_TICKS)
    ingredient_cook_times: dict[str, CookTicks] | None = None
    recipe_cook_times: dict[tuple[str, ...], CookTicks] = Field(default_factory=dict)
    order_bonus: int = Field(default=2, ge=0, le=MAX_ORDER_BONUS)
    partial_credit: bool = False
    order_mode: str = Field(default="menu", pattern="^(menu|queue)$")
    """"menu": any listed recipe scores (Overcooked-AI); "queue": the orders
    are served one after another, and only the current one scores (HRT-ML)."""

    def soup_cook_time(self, ingredients: tuple[str, ...]) -> int:
        key = recipe_key(ingredients)
        if key in self.recipe_cook_times:
            return self.recipe_cook_times[key]
        if self.ingredient_cook_times:
            return sum(self.ingredient_cook_times.get(i, 0) for i in key)
        return self.cook_time


class Trial(BaseModel):
    """The trial clock: how long a game lasts and how long a tick is."""

    model_config = ConfigDict(frozen=True, allow_inf_nan=False)

    seconds: float = Field(default=60.0, gt=0, le=MAX_TRIAL_SECONDS)
    tick_seconds: float = Field(default=0.25, ge=MIN_TICK_SECONDS, le=MAX_TICK_SECONDS)

    @model_validator(mode="after")
    def _some_ticks(self) -> Trial:
        ticks = self.seconds / self.tick_seconds
        if round(ticks) < 1:
            raise ValueError(f"a trial of {self.seconds:g} s has no tick of {self.tick_seconds:g} s"
                             " (seconds must be at least tick_seconds)")
        if ticks > MAX_TICKS:
            raise ValueError(f"{self.seconds:g} s of {self.tick_seconds:g} s ticks is "
                             f"{ticks:.0f} ticks, more than {MAX_TICKS}")
        return self

    @property
    def ticks(self) -> int:
        return round(self.seconds / self.tick_seconds)


@dataclass(frozen=True)
class Layout:
    """An immutable, validated kitchen. Build one with `hrtml_core.kitchen.load_layout`."""

    name: str
    terrain: tuple[str, ...]
    """Rows of tile characters; the chefs' start cells are floor here."""
    starts: tuple[Cell, Cell]
    """Start cells of chef 0 and chef 1 (the grid's `1` and `2`)."""
    orders: tuple[Order, ...]
    rules: Rules = field(default_factory=Rules)
    trial: Trial = field(default_factory=Trial)
    robot: int = 0
    """Index of the robot's chef (0 or 1); the other one is the human."""
    description: str = ""
    source: str = "<memory>"
    start: StartState | None = None
    """Objects placed, facings and held items at the start (Overcooked-AI's `start_state`);
    None: chefs on `starts` facing up, hands and counters empty."""

    @property
    def human(self) -> int:
        return self.seats.human

    @property
    def width(self) -> int:
        return len(self.terrain[0])

    @property
    def height(self) -> int:
        return len(self.terrain)

    def tile(self, cell: Cell) -> str:
        """The terrain character at an in-bounds cell (a chef's start is floor)."""
        x, y = cell
        return self.terrain[y][x]

    def in_bounds(self, cell: Cell) -> bool:
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def is_free(self, cell: Cell) -> bool:
        """Whether a chef can stand on the cell (floor)."""
        return self.in_bounds(cell) and self.tile(cell) == Tile.FLOOR

    @cached_property
    def free_cells(self) -> tuple[Cell, ...]:
        """Floor cells (starts included), row-major."""
        return tuple(
            (x, y)
            for y, row in enumerate(self.terrain)
            for x, ch in enumerate(row)
            if ch == Tile.FLOOR
        )

    @cached_property
    def positions(self) -> tuple[Position, ...]:
        """Interactable tiles with their ids, in row-major order."""
        out: list[Position] = []
        for y, row in enumerate(self.terrain):
            for x, ch in enumerate(row):
                if ch in INTERACTABLE:
                    out.append(Position(id=len(out), x=x, y=y, tile=Tile(ch)))
        return tuple(out)

    @cached_property
    def position_at(self) -> dict[Cell, Position]:
        """Cell -> position, for interactable cells."""
        return {p.cell: p for p in self.positions}

    def position(self, position_id: int) -> Position:
        """The position with this id; KeyError naming the valid range otherwise."""
        if not 0 <= position_id < len(self.positions):
            raise KeyError(
                f"no position {position_id} in layout {self.name!r} "
                f"(ids run from 0 to {len(self.positions) - 1})"
            )
        return self.positions[position_id]

    def positions_of(self, tile: Tile | str) -> tuple[Position, ...]:
        """Positions of one tile kind, in id order."""
        t = Tile(tile)
        return tuple(p for p in self.positions if p.tile == t)

    # Named accessors by tile kind. Each is a tuple of Position objects in id
    # order (use `p.id` for position ids, `p.cell` for grid cells).
    @cached_property
    def seats(self) -> Seats:
        """Which chef index is the robot's and which the human's."""
        return Seats(self.robot)

    @cached_property
    def counters(self) -> tuple[Position, ...]:
        return self.positions_of(Tile.COUNTER)

    @cached_property
    def pots(self) -> tuple[Position, ...]:
        return self.positions_of(Tile.POT)

    @cached_property
    def serving(self) -> tuple[Position, ...]:
        """The serving windows."""
        return self.positions_of(Tile.SERVING)

    @cached_property
    def onion_dispensers(self) -> tuple[Position, ...]:
        return self.positions_of(Tile.ONION)

    @cached_property
    def tomato_dispensers(self) -> tuple[Position, ...]:
        return self.positions_of(Tile.TOMATO)

    @cached_property
    def dish_dispensers(self) -> tuple[Position, ...]:
        return self.positions_of(Tile.DISH)

    def dispensers(self, item: str) -> tuple[Position, ...]:
        """Dispensers of an item ("onion", "tomato" or "dish"); KeyError for another item."""
        return self.positions_of(Tile.dispenser_of(item))

    @cached_property
    def ingredients_available(self) -> frozenset[str]:
        kinds = {ch for row in self.terrain for ch in row}
        return frozenset(name for name in INGREDIENTS if Tile.dispenser_of(name) in kinds)

    def order_value(self, ingredients: tuple[str, ...]) -> int | None:
        """Points of a listed recipe, or None when it is on no order."""
        key = recipe_key(ingredients)
        for order in self.orders:
            if order.recipe == key:
                return order.value
        return None
