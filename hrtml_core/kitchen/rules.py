"""The kitchen's dynamics: `Kitchen.step`, exactly Overcooked-AI's rules.

One tick: the chefs' interacts resolve first, chef 0 then chef 1, using the
positions before the move; then moves (a move always turns the chef; it moves
only onto floor; two chefs that would share a cell or swap cells both stay);
then the pots cook. Everything that depends on the layout alone is
precomputed in the constructor so that `step` stays a few dict lookups.
"""

from __future__ import annotations

from hrtml_core.errors import HrtmlError
from hrtml_core.kitchen.actions import ACTIONS, DIRECTION_OF, DIRECTIONS, UP, step_cell
from hrtml_core.kitchen.layout import INGREDIENTS, Cell, Layout, Tile
from hrtml_core.kitchen.scoring import Scorer
from hrtml_core.kitchen.state import (
    Chef,
    Event,
    EventKind,
    KitchenState,
    Soup,
    StepResult,
    item_name,
)

_PICKED, _PLACED, _ADDED = EventKind.PICKED, EventKind.PLACED, EventKind.ADDED_TO_POT
_STARTED, _READY, _PLATED = EventKind.STARTED_COOKING, EventKind.SOUP_READY, EventKind.PLATED
_DELIVERED, _BLOCKED = EventKind.DELIVERED, EventKind.BLOCKED
_COUNTER, _POT, _SERVING = Tile.COUNTER, Tile.POT, Tile.SERVING
_DISPENSED = {t: t.dispenses for t in Tile if t.is_dispenser}
_VALID_ACTIONS = frozenset(ACTIONS)


class ActionError(HrtmlError):
    """A joint action that is not two of the six actions."""


class Kitchen:
    """The rules for one layout. Stateless: states go in and come out of `step`."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.scorer = Scorer(layout)
        self.capacity = layout.rules.pot_capacity
        self._cook_time = layout.rules.soup_cook_time
        self._pid = {p.cell: p.id for p in layout.positions}
        # (cell, facing) -> (faced cell, its Tile or None when not interactable),
        # for every free cell.
        self._front: dict[tuple[Cell, tuple[int, int]], tuple[Cell, Tile | None]] = {}
        # (cell, action) -> cell after the move, ignoring the other chef.
        self._dest: dict[tuple[Cell, str], Cell] = {}
        for cell in layout.free_cells:
            for d in DIRECTIONS:
                faced = step_cell(cell, d)
                at = layout.position_at.get(faced)
                self._front[(cell, d)] = (faced, at.tile if at is not None else None)
            for action, d in DIRECTION_OF.items():
                nxt = step_cell(cell, d)
                self._dest[(cell, action)] = nxt if layout.is_free(nxt) else cell
        self._pots = tuple(p.cell for p in layout.pots)

    def reset(self) -> KitchenState:
        """The start state: the layout's `start` if it has one, else both chefs on their
        starts facing up, hands and pots empty."""
        start = self.layout.start
        if start is not None:
            (a, b), (fa, fb), (ha, hb) = start.starts, start.facings, start.held
            return KitchenState(chefs=(Chef(a, fa, ha), Chef(b, fb, hb)),
                                objects=dict(start.objects), timestep=start.timestep,
                                served=0, orders=self.layout.orders)
        a, b = self.layout.starts
        return KitchenState(chefs=(Chef(a, UP), Chef(b, UP)), objects={}, timestep=0, served=0,
                            orders=self.layout.orders)

    def step(self, state: KitchenState, joint_action: tuple[str, str]) -> StepResult:
        """Advance one tick. Returns the new state, the delivery reward and the events."""
        a0, a1 = joint_action
        if a0 not in _VALID_ACTIONS or a1 not in _VALID_ACTIONS:
            raise ActionError(
                f"invalid joint action {joint_action!r}: each must be one of {', '.join(ACTIONS)}"
            )
        tick = state.timestep
        c0, c1 = state.chefs
        objects = state.objects
        events: list[Event] = []
        reward = 0
        served = state.served
        h0, h1 = c0.held, c1.held

        if a0 == "interact" or a1 == "interact":
            objects = dict(objects)
            if a0 == "interact":
                h0, gained, served = self._interact(0, c0, h0, objects, events, tick, served)
                reward += gained
            if a1 == "interact":
                h1, gained, served = self._interact(1, c1, h1, objects, events, tick, served)
                reward += gained

        # Moves.
        p0, p1 = c0.cell, c1.cell
        d0, d1 = DIRECTION_OF.get(a0), DIRECTION_OF.get(a1)
        n0 = self._dest[(p0, a0)] if d0 else p0
        n1 = self._dest[(p1, a1)] if d1 else p1
        if n0 == n1 or (n0 == p1 and n1 == p0):
            if n0 != p0:
                events.append(Event(tick, _BLOCKED, 0, None))
            if n1 != p1:
                events.append(Event(tick, _BLOCKED, 1, None))
            n0, n1 = p0, p1
        f0 = d0 or c0.facing
        f1 = d1 or c1.facing
        if n0 != p0 or f0 != c0.facing or h0 is not c0.held:
            c0 = Chef(n0, f0, h0)
        if n1 != p1 or f1 != c1.facing or h1 is not c1.held:
            c1 = Chef(n1, f1, h1)

        # Cooking.
        for pot in self._pots:
            soup = objects.get(pot)
            if soup is not None and soup.cooking_tick >= 0 and soup.cooking_tick < soup.cook_time:
                if objects is state.objects:
                    objects = dict(objects)
                cooked = Soup(soup.ingredients, soup.cooking_tick + 1, soup.cook_time)
                objects[pot] = cooked
                if cooked.cooking_tick >= cooked.cook_time:
                    events.append(
                        Event(tick, _READY, None, self._pid[pot], "soup", cooked.ingredients)
                    )

        return StepResult(KitchenState((c0, c1), objects, tick + 1, served, state.orders),
                          reward, events)

    def _interact(self, idx, chef, held, objects, events, tick, served):
        """One chef's interact with the tile it faces; mutates `objects` (a fresh copy)."""
        cell, tile = self._front[(chef.cell, chef.facing)]
        if tile is _COUNTER:
            here = objects.get(cell)
            if held is not None and here is None:
                objects[cell] = held
                events.append(Event(tick, _PLACED, idx, self._pid[cell], item_name(held),
                                    held.ingredients if type(held) is Soup else ()))
                return None, 0, served
            if held is None and here is not None:
                del objects[cell]
                events.append(Event(tick, _PICKED, idx, self._pid[cell], item_name(here),
                                    here.ingredients if type(here) is Soup else ()))
                return here, 0, served
            return held, 0, served
        if tile in _DISPENSED:
            if held is None:
                item = _DISPENSED[tile]
                events.append(Event(tick, _PICKED, idx, self._pid[cell], item))
                return item, 0, served
            return held, 0, served
        if tile is _POT:
            soup = objects.get(cell)
            if held is None:
                if soup is not None and soup.cooking_tick < 0 and soup.ingredients:
                    time = self._cook_time(soup.ingredients)
                    objects[cell] = Soup(soup.ingredients, 0, time)
                    events.append(Event(tick, _STARTED, idx, self._pid[cell], "soup",
                                        soup.ingredients))
                    if time == 0:
                        events.append(Event(tick, _READY, None, self._pid[cell], "soup",
                                            soup.ingredients))
                return None, 0, served
            if held == "dish":
                if soup is not None and soup.is_ready:
                    del objects[cell]
                    events.append(Event(tick, _PLATED, idx, self._pid[cell], "soup",
                                        soup.ingredients))
                    return soup, 0, served
                return held, 0, served
            if held in INGREDIENTS:
                if soup is None:
                    soup = Soup(())
                if soup.cooking_tick < 0 and len(soup.ingredients) < self.capacity:
                    objects[cell] = Soup(soup.ingredients + (held,))
                    events.append(Event(tick, _ADDED, idx, self._pid[cell], held,
                                        soup.ingredients + (held,)))
                    return None, 0, served
            return held, 0, served
        if tile is _SERVING and type(held) is Soup:
            points = self.scorer.points(held.ingredients, served)
            events.append(Event(tick, _DELIVERED, idx, self._pid[cell], "soup",
                                held.ingredients, points))
            return None, points, served + 1
        return held, 0, served
