"""Stepping aside for the human: what the states say about it, and where to step to.

The executor sees only states, so `HumanWatch` keeps the last few cells of
both chefs to tell a human walking toward the robot, pressing against it or
mirroring its dodges. `Yielder` runs one yield at a time: it picks a refuge
that leaves the human a way past (`_choose_refuge`), walks there, stays a
moment and ends, then cools down so the robot does not oscillate between
yielding and pushing.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from hrtml_core.framework.robot.floor_search import FloorSearch
from hrtml_core.kitchen.actions import DIRECTIONS, step_cell
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import Chef, KitchenState
from hrtml_core.kitchen.usable import usable_tile
from hrtml_core.planning import CostTable
from hrtml_core.planning.separation import Separation

MIN_DWELL = 1
"""Ticks the robot stays on its refuge before resuming."""
COOLDOWN = 4
"""Ticks after a yield during which no new yield starts (no oscillation)."""
MAX_YIELD = 30
"""A yield that has not ended after this many ticks is given up."""
PRESS_MEMORY = 8
"""Ticks the robot remembers that the human was stuck against it (to leave a nook later)."""
_HISTORY = 4


class HumanWatch:
    """What the last few states say about the human, as seen from the robot."""

    def __init__(self, table: CostTable, critical: tuple[bool, ...]) -> None:
        self._table = table
        self._index = table.index
        self._critical = critical
        self.history: deque[Cell] = deque(maxlen=_HISTORY)
        """The human's last cells."""
        self.mine: deque[Cell] = deque(maxlen=3)
        """The robot's last cells."""
        self.standing: Cell | None = None
        """A cell where the human stood still while we made room: it is not pushing there."""
        self.pressed = 0
        """Ticks left of remembering that the human was stuck against us."""

    def observe(self, me: Chef, other: Chef) -> None:
        """Take in this tick's cells; call once per tick, first."""
        self.history.append(other.cell)
        self.mine.append(me.cell)
        if other.cell != self.standing:
            self.standing = None
        if self.stuck_against(me.cell, other):
            self.pressed = PRESS_MEMORY
        elif self.pressed:
            self.pressed -= 1

    def dancing(self) -> bool:
        """Both chefs stepped back to where they were two ticks ago: mirrored dodging."""
        mine, theirs = self.mine, self.history
        return (len(mine) == 3 and len(theirs) >= 3 and mine[0] == mine[2] != mine[1]
                and theirs[-3] == theirs[-1] != theirs[-2])

    def stuck_against(self, r: Cell, other: Chef) -> bool:
        """The human has faced us from next to us for two ticks without moving.

        States cannot tell a human pushing against us from one standing there
        facing us; a human that did not move while we made room for it is
        taken to be standing (`standing`) until it moves.
        """
        h, hist, mine = other.cell, self.history, self.mine
        return (h != self.standing and abs(r[0] - h[0]) + abs(r[1] - h[1]) == 1
                and step_cell(h, other.facing) == r and len(hist) >= 3 and len(mine) >= 3
                and hist[-3] == hist[-2] == h and mine[-3] == mine[-2] == r)

    def in_the_way(self, me: Chef, other: Chef, idle: bool) -> bool:
        """The human was recently stuck against us, or (idle) we are next to it on a critical cell.

        The memory matters in a one-cell nook: the robot can only leave once
        the human has backed off, and by then the human is no longer next to it.
        """
        r, h = me.cell, other.cell
        if self.pressed:
            return True
        return idle and abs(r[0] - h[0]) + abs(r[1] - h[1]) == 1 \
            and self._critical[self._index[r]]

    def approaching(self, r: Cell, other: Chef) -> bool:
        """The human is next to us facing us, or walked 2 cells closer over the last 2 ticks.

        A steady approach, not one step: a human wandering about in front of
        the robot must not send it retreating down a corridor. Far away, the
        human's facing is no evidence (it turns at every corner), so it is
        used only next to us.
        """
        h = other.cell
        if h not in self._index:
            return False
        dist = self._table.distance
        d = dist(h, r)
        if d is None:
            return False
        if d == 1:
            return h != self.standing and step_cell(h, other.facing) == r
        hist = self.history
        if len(hist) < 3 or hist[-3] not in self._index:
            return False
        before = dist(hist[-3], r)
        return before is not None and before - d >= 2


REFUGE_CANDIDATES = 64
"""Equally good refuges whose route to the goal is checked (nearest first), at most."""


class Yielder:
    """One yield at a time: its refuge, the ticks spent on it, and the cool-down after it.

    `route_overlap(c, mask)` is the executor's: how many cells of `mask` its
    route from cell c to its goal crosses.
    """

    def __init__(self, layout: Layout, table: CostTable, search: FloorSearch,
                 watch: HumanWatch, critical: tuple[bool, ...],
                 route_overlap: Callable[[int, int], int]) -> None:
        self.layout = layout
        self._index = table.index
        self._cells = table.cells
        self._search = search
        self._watch = watch
        self._critical = critical
        self._route_overlap = route_overlap
        self._stations = tuple((p.tile, p.cell) for p in layout.positions)
        self._nbr = table.neighbours
        index = self._index
        self._front_mask = tuple(  # per position: the cells a chef interacts with it from
            sum(1 << index[c] for dx, dy in DIRECTIONS if (c := (p.x - dx, p.y - dy)) in index)
            for p in layout.positions
        )
        self.refuge: int | None = None
        """The cell index the robot is yielding to (None: not yielding)."""
        self.cooldown = 0
        self._dwell = 0
        self._ticks = 0
        self._likely = 0
        self._from: Cell | None = None

    @property
    def active(self) -> bool:
        return self.refuge is not None

    def cool_down(self) -> None:
        """One tick of the cool-down passes."""
        if self.cooldown:
            self.cooldown -= 1

    def start(self, state: KitchenState, me: Chef, other: Chef, strict: bool = False) -> bool:
        """Start a yield when some refuge is better than staying; whether one started."""
        hi = self._index.get(other.cell, -1)
        if hi < 0:
            return False
        self._likely = self._likely_cells(other, state)
        refuge = self._choose_refuge(self._index[me.cell], hi, strict)
        if refuge is None:
            return False
        self.refuge, self._dwell, self._ticks = refuge, 0, 0
        self._from = other.cell
        self._watch.pressed = 0
        return True

    def step(self, me: Chef, other: Chef) -> str | None:
        """The next move of the current yield; None when it has ended."""
        assert self.refuge is not None
        self._ticks += 1
        ri = self._index[me.cell]
        hi = self._index.get(other.cell, -1)
        if ri == self.refuge:
            self._dwell += 1
            if self._dwell > MIN_DWELL or self._ticks > MAX_YIELD:
                self._end(other)
                return None
            return "stay"
        if self._ticks > MAX_YIELD:
            self._end(other)
            return None
        action = self._search.first_step(ri, self.refuge, hi)
        if action is None and hi >= 0:  # the human cut us off from the refuge: pick another
            refuge = self._choose_refuge(ri, hi)
            if refuge is not None:
                self.refuge = refuge
                action = self._search.first_step(ri, refuge, hi)
        if action is None:
            self._end(other)
        return action

    def _end(self, other: Chef) -> None:
        if other.cell == self._from:  # it did not use the room we made: it is standing
            self._watch.standing = other.cell
        self.refuge = None
        self.cooldown = COOLDOWN

    def _likely_cells(self, other: Chef, state: KitchenState) -> int:
        """Bitmask of the cells the human may be heading for: in front of tiles it can use now.

        What the human holds says where it is going (an onion: a pot that
        takes it; empty hands: a dispenser, an item on a counter, a pot to
        start). Putting something down on a counter is left out: any counter
        will do for that, so it says nothing about where the human goes.
        """
        mask, held, objects = 0, other.held, state.objects
        capacity = self.layout.rules.pot_capacity
        for i, (tile, cell) in enumerate(self._stations):
            if (not tile.is_counter or held is None) and \
                    usable_tile(tile, objects.get(cell), held, capacity):
                mask |= self._front_mask[i]
        return mask

    def _choose_refuge(self, ri: int, hi: int, strict: bool = False) -> int | None:
        """A cell to step aside to, or None when no cell is better than staying.

        The human is presumed to be heading past us, into B: our cell and the
        cells it can reach only through our cell. Candidates are the cells we
        can reach without crossing the human, ranked by the cells of B the
        human could no longer reach with us standing there: first those it
        likely heads for (`_likely_cells`), then all; then by how many cells of
        B our own route to the goal crosses from there (so we step into a
        pocket between us and our goal, not ahead of the human); then critical
        cells last, fewer steps, row-major order.
        """
        sep = Separation(self._nbr, hi)  # what each cell cuts off from the human, in one search
        behind = sep.lost_mask(ri)
        likely = behind & self._likely
        lost_behind, lost_likely = sep.counter(behind), sep.counter(likely)
        dist = self._search.distances(ri, hi)
        scored: list[tuple[tuple[int, int], int, int]] = []
        for c, d in enumerate(dist):
            if d > 0:
                scored.append(((lost_likely.count(c), lost_behind.count(c)), d, c))
        if not scored:
            return None
        least = min(s[0] for s in scored)
        if least >= (likely.bit_count(), behind.bit_count()) \
                or (strict and least[0] >= likely.bit_count()):
            return None
        cells, critical = self._cells, self._critical
        # Ranked by (route overlap, critical, steps, row, column): the route check plans,
        # so it runs nearest first and stops at an overlap of 0 or REFUGE_CANDIDATES.
        tied = sorted((critical[c], d, cells[c][1], cells[c][0], c)
                      for s, d, c in scored if s == least)
        best: tuple[int, bool, int, int, int, int] | None = None
        for rest in tied[:REFUGE_CANDIDATES]:
            key = (self._route_overlap(rest[-1], behind), *rest)
            if best is None or key < best:
                best = key
            if key[0] == 0:
                break
        assert best is not None
        return best[-1]
