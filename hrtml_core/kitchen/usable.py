"""What a chef can use: whether an interact at a tile would do something with what it holds.

The kitchen's rules (`rules.Kitchen`) say what an interact does; these pure
predicates say beforehand whether it would do anything, for the robot's
executor, the robot agent and the rules backend alike.
"""

from __future__ import annotations

from hrtml_core.kitchen.layout import INGREDIENTS, Layout, Tile
from hrtml_core.kitchen.state import Item, KitchenState, Soup


def usable(layout: Layout, target: int, held: Item | None, state: KitchenState) -> bool:
    """Whether an interact at `target` would do something with `held` in this state.

    Counter: put needs it empty, get needs an item on it. Dispensers: empty
    hands. Pot: an ingredient needs a pot that is not full and not cooking;
    empty hands need an idle soup with ingredients (starts cooking); a dish
    needs a ready soup; a soup in hand never. Serving window: a soup in hand.
    """
    pos = layout.position(target)
    return usable_tile(pos.tile, state.objects.get(pos.cell), held,
                       layout.rules.pot_capacity)


def usable_tile(tile: Tile, here: Item | None, held: Item | None, capacity: int) -> bool:
    """`usable` from the tile kind, what lies there and the pot capacity."""
    if tile.is_counter:
        return here is None if held is not None else here is not None
    if tile.is_dispenser:
        return held is None
    if tile.is_pot:
        soup = here if isinstance(here, Soup) else None
        if held is None:
            return pot_can_start(soup)
        if held == "dish":
            return soup is not None and soup.is_ready
        if held in INGREDIENTS:
            return pot_takes(soup, capacity)
        return False
    if tile.is_serving:
        return isinstance(held, Soup)
    return False


def pot_takes(soup: Soup | None, capacity: int) -> bool:
    """Whether a pot with this soup (None: empty) takes another ingredient."""
    return soup is None or (soup.is_idle and len(soup.ingredients) < capacity)


def pot_can_start(soup: Soup | None) -> bool:
    """Whether a pot with this soup can be started: idle, with ingredients."""
    return soup is not None and soup.is_idle and bool(soup.ingredients)
