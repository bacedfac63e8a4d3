"""Courtesy: an idle robot does not wait where the human has to pass.

Why: on one-cell-wide corridors (the hard layout) a robot with nothing to do
this tick -- no subtask, waiting for its reasoning's answer, or waiting at its
goal for a pot to cook -- stood wherever it was or parked by a guess of the
human's way taken from the Manager's assignment alone. With a slow or wrong
backend that assignment is often stale, so the robot parked in the corridor to
the pot while the human carried an onion there, and the human lost seconds
yielding to it. The executor's yield (`yielding.py`) only reacts once the human
is against the robot; this rule acts before, from the states alone.

Where the human may go: its Manager subtask's targets (weight 2) and every
station it can use with what it holds (weight 1; counters only when they hold
something and its hands are empty, since any counter takes an item). A cell's
*cost* is the weight of the targets whose shortest way from the human passes
through it (the doorstep included). A robot on a cell of cost > 0, or next to
the human on a corridor (critical) cell, moves to the cheapest cell it can
reach without crossing the human -- cells no station needs first, then the
nearest, then the one farther from the human, then the one nearer its own
targets -- but only when that cell is cheaper than where it stands. The caller
uses this only while the robot has no move to make; it never knows the mode.
"""

from __future__ import annotations

from hrtml_core.kitchen.actions import DIRECTIONS, step_cell
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import KitchenState
from hrtml_core.kitchen.usable import usable_tile
from hrtml_core.planning import CostTable

ASSIGNED_WEIGHT = 2
"""Weight of the human's Manager subtask targets against a station it merely could use (1)."""


class Courtesy:
    """Where an idle robot should wait so that it is off the human's likely ways."""

    def __init__(self, layout: Layout, costs: CostTable, blocking: frozenset[Cell]) -> None:
        self.layout = layout
        self.costs = costs
        self._free = frozenset(layout.free_cells)
        self._critical = frozenset(critical_cells(layout))
        self._blocking = blocking
        self._doors = tuple(
            tuple(c for d in DIRECTIONS if (c := step_cell(p.cell, d)) in self._free)
            for p in layout.positions)

    def human_targets(self, state: KitchenState, human: int,
                      assigned: tuple[int, ...]) -> dict[int, int]:
        """Position id -> weight of the places the human may be heading for."""
        held = state.chefs[human].held
        objects, capacity = state.objects, self.layout.rules.pot_capacity
        weights = {p.id: 1 for p in self.layout.positions
                   if (not p.is_counter or (held is None and p.cell in objects))
                   and usable_tile(p.tile, objects.get(p.cell), held, capacity)}
        for t in assigned:
            weights[t] = ASSIGNED_WEIGHT
        return weights

    def cell_costs(self, human: Cell, targets: dict[int, int]) -> dict[Cell, int]:
        """Per free cell: the weight of the targets whose shortest way from the human crosses it."""
        dist = self.costs.distance
        cost = dict.fromkeys(self._free, 0)
        for t, weight in targets.items():
            way: set[Cell] = set()
            for door in self._doors[t]:
                total = dist(human, door)
                if total is None:
                    continue
                for c in self._free:
                    a, b = dist(human, c), dist(door, c)
                    if a is not None and b is not None and a + b == total:
                        way.add(c)
            for c in way:
                cost[c] += weight
        cost[human] = 0  # where it stands is not in its way
        return cost

    def _next_to_in_corridor(self, c: Cell, human: Cell) -> bool:
        return abs(c[0] - human[0]) + abs(c[1] - human[1]) == 1 and c in self._critical

    def refuge(self, me: Cell, human: Cell, targets: dict[int, int],
               own_targets: tuple[int, ...] = (), keep: Cell | None = None) -> Cell | None:
        """Where to wait: `me` when fine where it is, another cell, or None (nothing better).

        `keep` is the cell of a step aside under way: kept while no cell is cheaper.
        """
        cost = self.cell_costs(human, targets)
        here = (cost[me] + self._next_to_in_corridor(me, human), me in self._blocking)
        if here == (0, False):
            return me
        reach = _walk(self._free, me, blocked=human)
        homes = [_walk(self._free, d, blocked=human)
                 for t in own_targets for d in self._doors[t] if d != human]
        dist = self.costs.distance
        best: tuple | None = None
        for c, steps in reach.items():
            if c == me or self._next_to_in_corridor(c, human):
                continue
            home = min((s for h in homes if (s := h.get(c)) is not None), default=None)
            if own_targets and home is None:
                continue  # it could not get back to its own work from there
            key = (cost[c], c in self._blocking, c != keep, steps,
                   -(dist(human, c) or 0), home or 0, c[1], c[0], c)
            if best is None or key < best:
                best = key
        if best is None or best[:2] >= here:
            return None
        return best[-1]


def _walk(free: frozenset[Cell], start: Cell, blocked: Cell) -> dict[Cell, int]:
    """Steps from `start` to every free cell it reaches without entering `blocked`."""
    dist = {start: 0}
    frontier = [start]
    while frontier:
        nxt = []
        for c in frontier:
            for d in DIRECTIONS:
                n = step_cell(c, d)
                if n in free and n != blocked and n not in dist:
                    dist[n] = dist[c] + 1
                    nxt.append(n)
        frontier = nxt
    return dist
