"""Overcooked-AI 1.1.0's shaped reward, read off a tick's events.

Overcooked-AI pays each chef, on top of the delivery reward: `PLACEMENT_IN_POT_REW` for an
ingredient put in a pot, `SOUP_PICKUP_REWARD` for a soup taken out of a pot on a dish, and
`DISH_PICKUP_REWARD` for a dish taken from the dispenser when it is useful: no dish lies on
a counter and fewer chefs hold a dish than there are pots cooking, ready, or partly filled
(1 to capacity-1 ingredients, not cooking), the pots counted before the tick and the rest
as it is when that chef's interact resolves (after chef 0's). Its distance terms are 0 by
default and not supported here.
"""

from __future__ import annotations

from collections.abc import Mapping

from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.state import Event, EventKind, KitchenState

BASE_REW_SHAPING_PARAMS: dict[str, int] = {
    "PLACEMENT_IN_POT_REW": 3,
    "DISH_PICKUP_REWARD": 3,
    "SOUP_PICKUP_REWARD": 5,
}
"""Overcooked-AI's defaults (its three distance terms are 0)."""


class Shaper:
    """Shaped reward by chef for one layout."""

    def __init__(self, layout: Layout, params: Mapping[str, float] | None = None) -> None:
        unknown = set(params or {}) - set(BASE_REW_SHAPING_PARAMS)
        if unknown:
            raise ValueError(f"unknown shaping params {sorted(unknown)}; known: "
                             + ", ".join(BASE_REW_SHAPING_PARAMS))
        p = {**BASE_REW_SHAPING_PARAMS, **(params or {})}
        self.potting, self.dish, self.soup = (p["PLACEMENT_IN_POT_REW"], p["DISH_PICKUP_REWARD"],
                                              p["SOUP_PICKUP_REWARD"])
        self.pots = tuple(pos.cell for pos in layout.pots)
        self.counters = frozenset(pos.cell for pos in layout.counters)
        self.dispensers = frozenset(pos.id for pos in layout.dispensers("dish"))
        self.partly = range(1, layout.rules.pot_capacity)

    def rewards(self, before: KitchenState, events: list[Event]) -> tuple[float, float]:
        """(chef 0's, chef 1's) shaped reward for the tick from `before` with `events`."""
        out = [0.0, 0.0]
        dish_counts: list[int] | None = None
        for e in events:
            if e.chef is None:
                continue
            kind = e.kind
            if kind is EventKind.ADDED_TO_POT:
                out[e.chef] += self.potting
            elif kind is EventKind.PLATED:
                out[e.chef] += self.soup
            elif kind is EventKind.PICKED and e.item == "dish" and e.position in self.dispensers:
                if dish_counts is None:
                    dish_counts = self._dish_counts(before, events, e.chef)
                on_counters, held, wanted = dish_counts
                if on_counters == 0 and held < wanted:
                    out[e.chef] += self.dish
        return out[0], out[1]

    def _dish_counts(self, before: KitchenState, events: list[Event],
                     chef: int) -> list[int]:
        """Dishes on counters and in hands when `chef` interacts, and pots that want one."""
        wanted = 0
        for cell in self.pots:
            soup = before.objects.get(cell)
            if soup is not None and (soup.cooking_tick >= 0 or len(soup.ingredients) in self.partly):
                wanted += 1
        on_counters = sum(1 for cell, item in before.objects.items()
                          if item == "dish" and cell in self.counters)
        held = sum(1 for c in before.chefs if c.held == "dish")
        if chef == 1:  # chef 0's interact has already resolved
            for e in events:
                if e.chef != 0:
                    continue
                if e.item == "dish" and e.kind is EventKind.PLACED:
                    on_counters, held = on_counters + 1, held - 1
                elif e.item == "dish" and e.kind is EventKind.PICKED:
                    held += 1
                    if e.position not in self.dispensers:
                        on_counters -= 1
                elif e.kind is EventKind.PLATED:
                    held -= 1
        return [on_counters, held, wanted]
