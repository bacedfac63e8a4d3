"""Precomputed action costs from every chef state to every interactable tile.

A chef state is (free cell, facing). The cost to a target position is the
fewest actions that leave the chef on a free cell next to the target, facing
it (Overcooked-AI motion: a move always turns, and moves only onto free
floor). A table is shared per terrain through a module-level cache; each
target's row is built by a reverse BFS from its goal states the first time
it is asked for (a big kitchen has thousands of counters, and a trial asks
for a few dozen), then subtask-graph edge costs, A* heuristics and Manager
queries are O(1) lookups. Rows are `array('i')`: 4 bytes a cell.

Why the BFS can work per cell rather than per state: a chef's next state
never depends on its current facing, only on the action. So a state costs 0
when it is a goal state, and otherwise the same for every facing of its
cell: one number per (cell, target) is enough.
"""

from __future__ import annotations

import threading
from array import array
from collections import deque
from collections.abc import Sequence
from time import perf_counter

from hrtml_core.kitchen.actions import DIRECTIONS, Direction
from hrtml_core.kitchen.layout import Cell, Layout

DIR_INDEX: dict[Direction, int] = {d: i for i, d in enumerate(DIRECTIONS)}
"""Direction -> index in `DIRECTIONS` (up, down, right, left); states are `cell * 4 + dir`."""

_CACHE_SIZE = 256
_DIST_ROWS = 256
"""Cell-to-cell distance rows kept per table (oldest dropped): bounded on any kitchen."""


class CostTable:
    """Costs to every position of one terrain; build with `cost_table(layout)`."""

    __slots__ = (
        "_behind",
        "_dist",
        "_g",
        "_goal",
        "_positions",
        "_row_lock",
        "build_seconds",
        "cells",
        "index",
        "layout_name",
        "neighbours",
        "terrain",
    )

    def __init__(self, layout: Layout) -> None:
        t0 = perf_counter()
        self.layout_name = layout.name
        self.terrain = layout.terrain
        self.cells: tuple[Cell, ...] = layout.free_cells
        index = {c: i for i, c in enumerate(self.cells)}
        self.index: dict[Cell, int] = index
        # neighbours[c][d]: the free cell one step from cell c in direction d, or -1.
        self.neighbours: tuple[tuple[int, ...], ...] = tuple(
            tuple(index.get((x + dx, y + dy), -1) for dx, dy in DIRECTIONS)
            for x, y in self.cells
        )
        # behind[c][d]: the free cell from which a move in direction d lands on c, or -1.
        self._behind = tuple(
            tuple(index.get((x - dx, y - dy), -1) for dx, dy in DIRECTIONS)
            for x, y in self.cells
        )
        self._positions = tuple(p.cell for p in layout.positions)
        self._goal: list[array[int] | None] = [None] * len(self._positions)
        self._g: list[array[int] | None] = [None] * len(self._positions)
        self._row_lock = threading.Lock()
        self._dist: dict[int, array[int]] = {}
        self.build_seconds = perf_counter() - t0

    def _rows(self, target: int) -> tuple[array[int], array[int]]:
        """The goal and cost rows of a target, built on first use (idempotent)."""
        goal, g = self._goal[target], self._g[target]
        if goal is None or g is None:
            px, py = self._positions[target]
            goal, g = self._bfs(px, py, self.index, self._behind)
            with self._row_lock:
                self._g[target] = g  # cost row first: a reader checks the goal row
                self._goal[target] = goal
        return goal, g

    def build_all(self) -> CostTable:
        """Build every target's row now (benchmarks; queries build rows as needed)."""
        t0 = perf_counter()
        for target in range(len(self._positions)):
            self._rows(target)
        self.build_seconds += perf_counter() - t0
        return self

    def _bfs(
        self, px: int, py: int, index: dict[Cell, int], behind: Sequence[Sequence[int]]
    ) -> tuple[array[int], array[int]]:
        """Reverse BFS over (cell, facing) states from the goal states of one target.

        Returns goal[c] (the facing index that makes cell c a goal, or -1) and
        g[c] (the cost of a non-goal facing at c, or -1 when unreachable).
        """
        n = len(self.cells)
        nbr = self.neighbours
        goal = array("i", [-1]) * n
        g = array("i", [-1]) * n
        queue: list[int] = []
        for d, (dx, dy) in enumerate(DIRECTIONS):
            c = index.get((px - dx, py - dy), -1)
            if c >= 0:
                goal[c] = d
                queue.append(c * 4 + d)
        head = 0
        while head < len(queue):
            s = queue[head]
            head += 1
            c, d = divmod(s, 4)
            nxt = (0 if goal[c] == d else g[c]) + 1
            # Predecessors: every facing of the cell behind (a move in d lands here),
            # and every facing of this cell when a move in d is blocked (a turn).
            for p in (behind[c][d], c if nbr[c][d] < 0 else -1):
                if p >= 0 and g[p] < 0:
                    g[p] = nxt
                    gp = goal[p]
                    queue.extend(p * 4 + f for f in range(4) if f != gp)
        return goal, g

    # -- queries -------------------------------------------------------------

    @property
    def n_targets(self) -> int:
        return len(self._positions)

    def cell_index(self, cell: Cell) -> int:
        """Index of a free cell; ValueError for a cell a chef cannot stand on."""
        try:
            return self.index[cell]
        except KeyError:
            raise ValueError(f"{cell} is not a free cell of layout {self.layout_name!r}") from None

    def _check_target(self, target: int) -> None:
        if not 0 <= target < len(self._positions):
            raise KeyError(
                f"no position {target} in layout {self.layout_name!r} "
                f"(ids run from 0 to {len(self._positions) - 1})"
            )

    def cost(self, cell: Cell, facing: Direction, target: int) -> int | None:
        """Fewest actions from (cell, facing) to stand next to `target` facing it."""
        self._check_target(target)
        c = self.cell_index(cell)
        goal, g = self._rows(target)
        if goal[c] == DIR_INDEX[facing]:
            return 0
        v = g[c]
        return None if v < 0 else v

    def cell_cost(self, cell: Cell, target: int) -> int | None:
        """Cost from `cell` with the best facing (for graph edge costs)."""
        self._check_target(target)
        c = self.cell_index(cell)
        goal, g = self._rows(target)
        if goal[c] >= 0:
            return 0
        v = g[c]
        return None if v < 0 else v

    def goal_states(self, target: int) -> tuple[tuple[Cell, Direction], ...]:
        """The (cell, facing) states from which `interact` acts on `target`."""
        self._check_target(target)
        return tuple(
            (self.cells[c], DIRECTIONS[d]) for c, d in enumerate(self._rows(target)[0]) if d >= 0
        )

    def between(self, source: int, target: int) -> int | None:
        """Cheapest cost from a state interacting with `source` to one interacting with `target`.

        The action cost between two subtasks at these positions (HRT-ML's edge cost).
        """
        self._check_target(source)
        self._check_target(target)
        goal_t, g_t = self._rows(target)
        best: int | None = None
        for c, d in enumerate(self._rows(source)[0]):
            if d < 0:
                continue
            v = 0 if goal_t[c] == d else g_t[c]
            if v >= 0 and (best is None or v < best):
                best = v
        return best

    def distance(self, a: Cell, b: Cell) -> int | None:
        """BFS steps between two free cells (facing ignored); None when disconnected.

        Symmetric: a search from either cell answers, so loops over many cells
        should keep the fixed cell first (`distance(goal, c)`).
        """
        ia, ib = self.cell_index(a), self.cell_index(b)
        row = self._dist.get(ia)
        if row is None and ib in self._dist:
            ia, ib = ib, ia
            row = self._dist[ia]
        if row is None:
            row = array("i", [-1]) * len(self.cells)
            row[ia] = 0
            queue = deque([ia])
            nbr = self.neighbours
            while queue:
                c = queue.popleft()
                for n in nbr[c]:
                    if n >= 0 and row[n] < 0:
                        row[n] = row[c] + 1
                        queue.append(n)
            with self._row_lock:
                if len(self._dist) >= _DIST_ROWS:
                    self._dist.pop(next(iter(self._dist)), None)
                self._dist[ia] = row
        v = row[ib]
        return None if v < 0 else v

    # Raw rows for planners (A* heuristics): goal facing index per cell, cost per cell.
    def goal_row(self, target: int) -> Sequence[int]:
        self._check_target(target)
        return self._rows(target)[0]

    def cost_row(self, target: int) -> Sequence[int]:
        self._check_target(target)
        return self._rows(target)[1]


_cache: dict[tuple[str, ...], CostTable] = {}
_lock = threading.Lock()


def build_cost_table(layout: Layout) -> CostTable:
    """Build a fresh table with every row (uncached; benchmarks use this)."""
    return CostTable(layout).build_all()


def cost_table(layout: Layout) -> CostTable:
    """The shared table for this layout's terrain, built on first use.

    Keyed by the terrain rows: costs and position ids depend on nothing else.
    """
    table = _cache.get(layout.terrain)
    if table is None:
        table = CostTable(layout)
        with _lock:
            if len(_cache) >= _CACHE_SIZE:
                _cache.pop(next(iter(_cache)))
            table = _cache.setdefault(layout.terrain, table)
    return table


def clear_cache() -> None:
    with _lock:
        _cache.clear()
