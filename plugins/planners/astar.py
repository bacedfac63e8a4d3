"""Optimal A* over (cell, facing) states, with the other chef as an obstacle."""

from __future__ import annotations

import heapq
from itertools import count

from hrtml_core.kitchen.actions import ACTION_OF, DIRECTIONS, Direction
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.planning import Plan, cost_table
from hrtml_core.planning.costs import DIR_INDEX

_MOVE_NAMES = tuple(ACTION_OF[d] for d in DIRECTIONS)


class AStarPlanner:
    """Cheapest plan, found by A* with the precomputed cost table as heuristic.

    The table ignores the other chef, so it is exact without `avoid` (A*
    walks straight down the optimal path) and a consistent lower bound with
    it (an obstacle only turns moves into turns, which never helps reach a
    goal). Ties: lower f, then deeper g, then first pushed, with moves tried
    in up/down/right/left order, so plans are deterministic.
    """

    name = "astar"

    def plan(
        self,
        layout: Layout,
        start: Cell,
        facing: Direction,
        target: int,
        avoid: Cell | None = None,
    ) -> Plan | None:
        table = cost_table(layout)
        goal, g_row = table.goal_row(target), table.cost_row(target)
        nbr = table.neighbours
        sc = table.cell_index(start)
        av = -1 if avoid is None or avoid == start else table.index.get(avoid, -1)

        s0 = sc * 4 + DIR_INDEX[facing]
        h0 = 0 if goal[sc] == s0 % 4 else g_row[sc]
        if h0 < 0:
            return None
        best_g = {s0: 0}
        parent: dict[int, tuple[int, int]] = {}
        tie = count()
        frontier = [(h0, 0, next(tie), s0)]
        while frontier:
            _, neg_g, _, s = heapq.heappop(frontier)
            g = -neg_g
            if g > best_g[s]:
                continue
            c, d = divmod(s, 4)
            if goal[c] == d:
                return self._reconstruct(table.cells[c], s, parent)
            g2 = g + 1
            for a in range(4):
                n = nbr[c][a]
                if n < 0 or n == av:
                    n = c  # blocked: the move only turns the chef
                s2 = n * 4 + a
                if s2 == s:
                    continue
                h = 0 if goal[n] == a else g_row[n]
                if h < 0 or g2 >= best_g.get(s2, 1 << 30):
                    continue
                best_g[s2] = g2
                parent[s2] = (s, a)
                heapq.heappush(frontier, (g2 + h, -g2, next(tie), s2))
        return None

    @staticmethod
    def _reconstruct(end: Cell, s: int, parent: dict[int, tuple[int, int]]) -> Plan:
        actions: list[str] = []
        facing = DIRECTIONS[s % 4]
        while s in parent:
            s, a = parent[s]
            actions.append(_MOVE_NAMES[a])
        actions.reverse()
        return Plan(actions=tuple(actions), cost=len(actions), end=end, facing=facing)

    def cost(
        self,
        layout: Layout,
        start: Cell,
        facing: Direction,
        target: int,
        avoid: Cell | None = None,
    ) -> int | None:
        if avoid is None:
            return cost_table(layout).cost(start, facing, target)
        plan = self.plan(layout, start, facing, target, avoid)
        return None if plan is None else plan.cost
