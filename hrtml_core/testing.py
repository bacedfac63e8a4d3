"""Conformance checks that any planner (built-in or third-party) can run on itself.

    from hrtml_core.testing import check_planner
    check_planner(MyPlanner())                 # legal plans, None iff unreachable
    check_planner(MyPlanner(), optimal=True)   # ... and never longer than the optimum

Plans are replayed with the motion rules (`hrtml_core.planning.motion`) and
compared with a plain BFS over (cell, facing) states written here, apart from
the cost tables, so the check also guards the tables.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Iterable, Sequence

from hrtml_core.kitchen.actions import DIRECTIONS, MOVES, Direction
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.planning.motion import faces, move, replay_moves
from hrtml_core.planning.protocol import Planner


class PlannerCheckError(AssertionError):
    """A planner broke the planner contract; the message names the failing query."""


def _layout(name: str, rows: str, starts: tuple[Cell, Cell]) -> Layout:
    return Layout(name=name, terrain=tuple(rows.strip("\n").split("\n")), starts=starts, orders=())


CHECK_LAYOUTS: tuple[Layout, ...] = (
    _layout("check-cramped", "XXPXX\nO   O\nX   X\nXDXSX", ((1, 2), (3, 1))),
    _layout("check-ring", "XXXPX\nX   P\nD X X\nO   X\nXOSXX", ((1, 1), (3, 3))),
    # The serving window and one pot can only be reached from isolated cells.
    _layout("check-walled", "XXXXXXX\nX  X SX\nO  XXXX\nX   P X\nXDXXXXX", ((1, 1), (2, 3))),
    _layout(
        "check-maze",
        "XXXXXXXXX\nX   X   X\nX X X X O\nP X   X X\nX XXXXX X\nX   D   S\nXXXXXXXXX",
        ((1, 1), (7, 5)),
    ),
)
"""Small layouts covering open rooms, a ring, unreachable stations and dead ends."""


def reference_costs(
    layout: Layout, target: int, avoid: Cell | None = None
) -> dict[tuple[Cell, Direction], int]:
    """Plain reverse BFS: cost of every reachable (cell, facing) state to `target`."""
    states = [(c, d) for c in layout.free_cells for d in DIRECTIONS]
    back: dict[tuple[Cell, Direction], list[tuple[Cell, Direction]]] = {s: [] for s in states}
    for cell, facing in states:
        for action in MOVES:
            back[move(layout, cell, facing, action, avoid)].append((cell, facing))
    dist: dict[tuple[Cell, Direction], int] = {}
    queue: deque[tuple[Cell, Direction]] = deque()
    for s in states:
        if s[0] != avoid and faces(layout, s[0], s[1], target):
            dist[s] = 0
            queue.append(s)
    while queue:
        s = queue.popleft()
        for p in back[s]:
            if p not in dist and p[0] != avoid:
                dist[p] = dist[s] + 1
                queue.append(p)
    return dist


def _fail(planner: Planner, layout: Layout, query: tuple, why: str) -> PlannerCheckError:
    start, facing, target, avoid = query
    return PlannerCheckError(
        f"planner {getattr(planner, 'name', planner)!r} on layout {layout.name!r}, "
        f"start={start} facing={facing} target={target} avoid={avoid}: {why}"
    )


def check_plan(
    planner: Planner,
    layout: Layout,
    start: Cell,
    facing: Direction,
    target: int,
    avoid: Cell | None,
    expected: int | None,
    optimal: bool = False,
) -> None:
    """Check one query against the optimal cost `expected` (None: unreachable)."""
    query = (start, facing, target, avoid)
    plan = planner.plan(layout, start, facing, target, avoid)
    cost = planner.cost(layout, start, facing, target, avoid)
    if plan is None or expected is None:
        if plan is not None or expected is not None or cost is not None:
            raise _fail(planner, layout, query, f"plan {plan}, cost {cost}, optimum {expected}")
        return
    actions = tuple(plan.actions)
    if plan.cost != len(actions) or cost != plan.cost:
        raise _fail(planner, layout, query, f"cost {plan.cost}/{cost} but {len(actions)} actions")
    bad = [a for a in actions if a not in MOVES and a != "stay"]
    if bad:
        raise _fail(planner, layout, query, f"plan contains {bad} (plans only move and turn)")
    visited = replay_moves(layout, start, facing, actions, avoid)
    cells = {c for c, _ in visited}
    if avoid in cells or not all(layout.is_free(c) for c in cells):
        raise _fail(planner, layout, query, f"replay enters {sorted(cells)}")
    end = visited[-1]
    if end != (tuple(plan.end), tuple(plan.facing)):
        raise _fail(planner, layout, query, f"replay ends at {end}, plan says {plan.end, plan.facing}")
    if not faces(layout, end[0], end[1], target):
        raise _fail(planner, layout, query, f"plan ends at {end}, not facing the target")
    if plan.cost < expected or (optimal and plan.cost != expected):
        raise _fail(planner, layout, query, f"cost {plan.cost}, optimum {expected}")


def check_planner(
    planner: Planner,
    layouts: Iterable[Layout] = CHECK_LAYOUTS,
    *,
    optimal: bool = False,
    starts_per_target: int = 6,
    avoids: int = 2,
    seed: int = 0,
) -> int:
    """Run the planner contract over layouts and every target; returns the number of queries.

    For each target: `starts_per_target` seeded random (cell, facing) starts, with no
    obstacle and with each of `avoids` random other-chef cells. Raises
    `PlannerCheckError` at the first broken query.
    """
    if not isinstance(planner, Planner):
        raise PlannerCheckError(f"{planner!r} does not follow hrtml_core.planning.Planner")
    rng = random.Random(seed)
    n = 0
    for layout in layouts:
        free: Sequence[Cell] = layout.free_cells
        table = cost_table(layout)
        avoid_cells: list[Cell | None] = [None, *rng.sample(list(free), min(avoids, len(free)))]
        for target in range(len(layout.positions)):
            for avoid in avoid_cells:
                ref = reference_costs(layout, target, avoid)
                for _ in range(starts_per_target):
                    start = rng.choice([c for c in free if c != avoid] or list(free))
                    facing = rng.choice(DIRECTIONS)
                    expected = ref.get((start, facing))
                    if avoid is None and table.cost(start, facing, target) != expected:
                        raise PlannerCheckError(
                            f"cost table of {layout.name!r} says "
                            f"{table.cost(start, facing, target)} from {start} {facing} to "
                            f"{target}, plain BFS says {expected}"
                        )
                    check_plan(planner, layout, start, facing, target, avoid, expected, optimal)
                    n += 1
    return n
