"""Kitchen state: small immutable tuples, cheap to build on every tick.

States are values: `Kitchen.step` never changes the state it is given. The
`objects` dict of a state is shared with later states until a step changes
it (copy on write), so treat it as read-only.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

from hrtml_core.kitchen.actions import Direction
from hrtml_core.kitchen.layout import Cell, Order


class Soup(NamedTuple):
    """A soup in a pot, on a dish in a chef's hands, or on a counter."""

    ingredients: tuple[str, ...]
    """In the order they were added."""
    cooking_tick: int = -1
    """-1 until cooking starts; then the ticks cooked so far."""
    cook_time: int = 0
    """Ticks to cook, fixed when cooking starts (0 while idle)."""

    @property
    def is_idle(self) -> bool:
        return self.cooking_tick < 0

    @property
    def is_ready(self) -> bool:
        return self.cooking_tick >= 0 and self.cooking_tick >= self.cook_time

    @property
    def is_cooking(self) -> bool:
        return self.cooking_tick >= 0 and self.cooking_tick < self.cook_time

    @property
    def name(self) -> str:
        return "soup"


Item = str | Soup
"""What can be held or put down: "onion", "tomato", "dish", or a `Soup`."""


def item_name(item: Item | None) -> str | None:
    if item is None:
        return None
    return item if isinstance(item, str) else "soup"


class Chef(NamedTuple):
    cell: Cell
    facing: Direction
    held: Item | None = None


class KitchenState(NamedTuple):
    chefs: tuple[Chef, Chef]
    objects: dict[Cell, Item]
    """Items lying on counters and soups in pots, by cell (insertion ordered)."""
    timestep: int = 0
    served: int = 0
    """Soups delivered so far; in queue mode, the index of the current order."""
    orders: tuple[Order, ...] = ()
    """The layout's orders (shared, never copied), so a state describes itself."""


class EventKind(StrEnum):
    PICKED = "picked"
    PLACED = "placed"
    ADDED_TO_POT = "added_to_pot"
    STARTED_COOKING = "started_cooking"
    SOUP_READY = "soup_ready"
    PLATED = "plated"
    DELIVERED = "delivered"
    BLOCKED = "blocked"


class Event(NamedTuple):
    """Something that happened in one tick; drives status monitoring and logs.

    `chef` is None for the kitchen's own events (a soup becoming ready);
    `position` is the position id of the tile involved (None for BLOCKED).
    """

    tick: int
    kind: EventKind
    chef: int | None
    position: int | None
    item: str | None = None
    ingredients: tuple[str, ...] = ()
    points: int = 0


class StepResult(NamedTuple):
    state: KitchenState
    reward: int
    events: list[Event]
