"""HRT-ML's Greedy Action Planner: a bounded, greedy depth-first search."""

from __future__ import annotations

from hrtml_core.kitchen.actions import ACTION_OF, DIRECTIONS, Direction
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.planning import Plan, cost_table
from hrtml_core.planning.costs import DIR_INDEX, CostTable

_MOVE_NAMES = tuple(ACTION_OF[d] for d in DIRECTIONS)


class GreedyDFSPlanner:
    """Depth-first search that tries the neighbour nearest the target first.

    As in HRT-ML (paper, "Greedy Action Planner"): neighbours are ordered by
    Manhattan distance to the target tile (ties: up, down, right, left);
    cells already on the current path are not revisited; the cheapest
    complete plan is kept, and a branch is cut once its cost plus the
    Manhattan lower bound reaches the best plan's cost. The search stops
    after `budget` node expansions with the best plan so far, so on large or
    winding layouts the plan can be longer than A*'s: use the `astar`
    planner when optimality matters. If the budget runs out before any plan
    is found, the search goes on as a plain DFS that never re-expands a cell,
    so a reachable target always gets a plan (`None` means unreachable).
    `max_depth` bounds the number of moves (default: the number of free
    cells, which no simple path exceeds); a smaller bound can miss targets.
    """

    name = "greedy-dfs"

    def __init__(self, budget: int = 2000, max_depth: int | None = None) -> None:
        if budget < 1:
            raise ValueError("budget must be at least 1")
        self.budget = budget
        self.max_depth = max_depth

    def plan(
        self,
        layout: Layout,
        start: Cell,
        facing: Direction,
        target: int,
        avoid: Cell | None = None,
    ) -> Plan | None:
        table = cost_table(layout)
        goal = table.goal_row(target)
        cells, nbr = table.cells, table.neighbours
        sc = table.cell_index(start)
        av = -1 if avoid is None or avoid == start else table.index.get(avoid, -1)
        f0 = DIR_INDEX[facing]

        if goal[sc] >= 0:  # already next to the target: at most a turn
            dirs = [] if goal[sc] == f0 else [goal[sc]]
            return self._plan(table, sc, dirs, goal[sc])
        if not _reachable(nbr, goal, sc, av):
            return None

        tx, ty = layout.position(target).cell
        man = [abs(x - tx) + abs(y - ty) for x, y in cells]
        depth_bound = self.max_depth if self.max_depth is not None else len(cells)
        on_path = bytearray(len(cells))
        closed: bytearray | None = None

        def children(c: int) -> list[tuple[int, int]]:
            options = sorted(
                (man[n], a, n)
                for a, n in enumerate(nbr[c])
                if n >= 0 and n != av and not on_path[n]
            )
            return [(a, n) for _, a, n in reversed(options)]  # pop() takes the nearest

        best_cost = 1 << 30
        best: tuple[int, list[int]] | None = None
        path_cells = [sc]
        path_dirs: list[int] = []
        on_path[sc] = 1
        stack = [children(sc)]
        expansions = 1
        while stack:
            frame = stack[-1]
            if not frame:
                stack.pop()
                on_path[path_cells.pop()] = 0
                if path_dirs:
                    path_dirs.pop()
                continue
            a, n = frame.pop()
            if on_path[n]:
                continue
            g = len(path_dirs) + 1
            gd = goal[n]
            if gd >= 0:  # next to the target: stop here, turning to it if needed
                total = g if gd == a else g + 1
                if total < best_cost:
                    best_cost = total
                    best = (n, path_dirs + ([a] if gd == a else [a, gd]))
                continue
            if g + man[n] - 1 >= best_cost or g >= depth_bound:
                continue
            if expansions >= self.budget:
                if best is not None:
                    break
                if closed is None:
                    closed = bytearray(len(cells))
                if closed[n]:
                    continue
                closed[n] = 1
            expansions += 1
            on_path[n] = 1
            path_cells.append(n)
            path_dirs.append(a)
            stack.append(children(n))
        if best is None:
            return None
        end, dirs = best
        return self._plan(table, end, dirs, goal[end])

    @staticmethod
    def _plan(table: CostTable, end: int, dirs: list[int], facing: int) -> Plan:
        actions = tuple(_MOVE_NAMES[d] for d in dirs)
        return Plan(
            actions=actions, cost=len(actions), end=table.cells[end], facing=DIRECTIONS[facing]
        )

    def cost(
        self,
        layout: Layout,
        start: Cell,
        facing: Direction,
        target: int,
        avoid: Cell | None = None,
    ) -> int | None:
        plan = self.plan(layout, start, facing, target, avoid)
        return None if plan is None else plan.cost


def _reachable(
    nbr: tuple[tuple[int, ...], ...], goal: tuple[int, ...], start: int, avoid: int
) -> bool:
    """Whether any cell next to the target can be reached without entering `avoid`."""
    seen = {start}
    todo = [start]
    while todo:
        c = todo.pop()
        if goal[c] >= 0:
            return True
        for n in nbr[c]:
            if n >= 0 and n != avoid and n not in seen:
                seen.add(n)
                todo.append(n)
    return False
