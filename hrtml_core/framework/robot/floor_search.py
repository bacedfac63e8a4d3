"""Walks over the free floor with one cell closed (the human's): the robot's grid search.

Cells are the indices of a `CostTable` (`table.index`, `table.neighbours`).
The cost table knows the cheapest way to a tile; the robot also needs ways
around the human and which cells the human could still reach with the robot
standing somewhere, many times a tick, so results are cached per executor.
"""

from __future__ import annotations

from hrtml_core.kitchen.actions import ACTION_OF, DIRECTIONS
from hrtml_core.planning import CostTable

BFS_CACHE = 256
"""Cell searches kept (oldest dropped): bounded memory on any kitchen size."""


class FloorSearch:
    """Breadth-first search over a cost table's free cells, avoiding one cell; cached."""

    def __init__(self, table: CostTable) -> None:
        self._nbr = table.neighbours
        self._size = len(table.cells)
        self._dist_cache: dict[tuple[int, int], tuple[int, ...]] = {}

    def distances(self, src: int, avoid: int) -> tuple[int, ...]:
        """Steps from `src` to every cell without entering `avoid` (-1 unreachable)."""
        key = (src, avoid)
        got = self._dist_cache.get(key)
        if got is not None:
            return got
        nbr = self._nbr
        dist = [-1] * self._size
        if src != avoid:
            dist[src] = 0
            frontier = [src]
            while frontier:
                nxt = []
                for c in frontier:
                    for n in nbr[c]:
                        if n >= 0 and n != avoid and dist[n] < 0:
                            dist[n] = dist[c] + 1
                            nxt.append(n)
                frontier = nxt
        got = tuple(dist)
        if len(self._dist_cache) >= BFS_CACHE:
            self._dist_cache.pop(next(iter(self._dist_cache)))
        self._dist_cache[key] = got
        return got

    def first_step(self, ri: int, di: int, hi: int) -> str | None:
        """The first move of a shortest walk from cell ri to cell di around cell hi."""
        dist = self.distances(di, hi)
        if dist[ri] <= 0:
            return None
        for a, n in enumerate(self._nbr[ri]):
            if n >= 0 and n != hi and dist[n] == dist[ri] - 1:
                return ACTION_OF[DIRECTIONS[a]]
        return None

    def walk(self, src: int, dst: int) -> list[int] | None:
        """The cells of a shortest walk from src to dst, both included (None: no way)."""
        dist = self.distances(dst, -1)
        if dist[src] < 0:
            return None
        route, cur = [src], src
        while dist[cur] > 0:
            cur = next(n for n in self._nbr[cur] if n >= 0 and dist[n] == dist[cur] - 1)
            route.append(cur)
        return route
