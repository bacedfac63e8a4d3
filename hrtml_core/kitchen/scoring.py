"""Points for a delivered soup: Overcooked-AI's rule plus HRT-ML's partial credit.

See docs/layout-format.md ("Scoring") for the formula in words.
"""

from __future__ import annotations

from collections import Counter

from hrtml_core.kitchen.layout import Layout, Order, recipe_key


def partial_credit(order: Order, ingredients: tuple[str, ...]) -> int:
    """floor(value * max(0, matched - wrong) / len(order)), matched/wrong as multisets."""
    want = Counter(order.ingredients)
    have = Counter(ingredients)
    matched = sum((want & have).values())
    wrong = sum((have - want).values())
    return order.value * max(0, matched - wrong) // len(order.ingredients)


def order_points(order: Order, bonus_factor: int) -> int:
    return order.value * bonus_factor if order.bonus else order.value


class Scorer:
    """Scores deliveries for one layout; memoised, since few recipes exist."""

    def __init__(self, layout: Layout) -> None:
        self.orders = layout.orders
        self.rules = layout.rules
        self._cache: dict[tuple[tuple[str, ...], int], int] = {}

    def candidates(self, served: int) -> tuple[Order, ...]:
        """The orders a delivery is scored against right now."""
        if not self.orders:
            return ()
        if self.rules.order_mode == "queue":
            return (self.orders[served % len(self.orders)],)
        return self.orders

    def current_order(self, served: int) -> Order | None:
        """The order to cook next: the queue's current one, or in menu mode the best-paying
        one per tick of work (cook time plus about 8 ticks per ingredient)."""
        found = self.candidates(served)
        if not found:
            return None
        if len(found) == 1:
            return found[0]

        def rate(order: Order) -> float:
            work = self.rules.soup_cook_time(order.ingredients) + 8 * len(order.ingredients)
            return order_points(order, self.rules.order_bonus) / max(work, 1)

        return max(found, key=rate)

    def points(self, ingredients: tuple[str, ...], served: int) -> int:
        queued = self.rules.order_mode == "queue" and self.orders
        key = (recipe_key(ingredients), served % len(self.orders) if queued else 0)
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        value = self._points(key[0], served)
        self._cache[key] = value
        return value

    def _points(self, recipe: tuple[str, ...], served: int) -> int:
        orders = self.candidates(served)
        for order in orders:
            if order.recipe == recipe:
                return order_points(order, self.rules.order_bonus)
        if self.rules.partial_credit and orders:
            return max(partial_credit(order, recipe) for order in orders)
        return 0
