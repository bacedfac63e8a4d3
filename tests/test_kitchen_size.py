"""Big kitchens: the per-tick searches are exact, incremental and bounded (issue 14).

Timings are in bench/layout_size.py; here: that the one-search refuge counts equal the
search-per-cell they replace, that lazily built cost rows equal the full table, and that
the caches stay bounded.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

from hrtml_plugins.planners.astar import AStarPlanner
from hypothesis import given, settings
from hypothesis import strategies as st

from hrtml_core.framework.robot import RobotExecutor
from hrtml_core.framework.robot.floor_search import BFS_CACHE
from hrtml_core.kitchen import load_layout
from hrtml_core.kitchen.layout_toml import parse_native
from hrtml_core.planning import build_cost_table, cost_table
from hrtml_core.planning.costs import _DIST_ROWS, CostTable
from hrtml_core.planning.separation import Separation

sys.path.insert(0, str(Path(__file__).parents[1] / "bench"))
from layout_size import kitchen


def _grid_graph(width: int, height: int, walls: set[int]) -> list[tuple[int, ...]]:
    """Neighbour lists of a width x height grid with some cells walled (index -1 links)."""
    def idx(x: int, y: int) -> int:
        return y * width + x

    nbr = []
    for y in range(height):
        for x in range(width):
            row = []
            for dx, dy in ((0, -1), (0, 1), (1, 0), (-1, 0)):
                nx_, ny = x + dx, y + dy
                ok = 0 <= nx_ < width and 0 <= ny < height and idx(nx_, ny) not in walls \
                    and idx(x, y) not in walls
                row.append(idx(nx_, ny) if ok else -1)
            nbr.append(tuple(row))
    return nbr


def _reach(nbr, src: int, avoid: int) -> set[int]:
    seen = {src} if src != avoid else set()
    stack = list(seen)
    while stack:
        c = stack.pop()
        for n in nbr[c]:
            if n >= 0 and n != avoid and n not in seen:
                seen.add(n)
                stack.append(n)
    return seen


@settings(max_examples=60, deadline=None)
@given(width=st.integers(2, 7), height=st.integers(1, 6), data=st.data())
def test_one_search_gives_what_each_blocked_cell_cuts_off(width, height, data):
    n = width * height
    walls = set(data.draw(st.lists(st.integers(0, n - 1), max_size=n // 2)))
    root = data.draw(st.integers(0, n - 1).filter(lambda c: c not in walls))
    mask = data.draw(st.integers(0, (1 << n) - 1))
    nbr = _grid_graph(width, height, walls)
    sep = Separation(nbr, root)
    counter = sep.counter(mask)
    for c in range(n):
        if c == root:
            continue
        lost = set(range(n)) - _reach(nbr, root, c)
        assert sep.lost_mask(c) == sum(1 << v for v in lost)
        assert counter.count(c) == sum(1 for v in lost if mask >> v & 1)


def test_cost_rows_built_on_demand_equal_the_full_table():
    layout = load_layout("counter_circuit")
    full = build_cost_table(layout)
    lazy = CostTable(layout)
    rng = random.Random(3)
    for _ in range(200):
        cell = rng.choice(layout.free_cells)
        target = rng.randrange(len(layout.positions))
        assert lazy.cell_cost(cell, target) == full.cell_cost(cell, target)
        assert lazy.between(target, 0) == full.between(target, 0)
        other = rng.choice(layout.free_cells)
        assert lazy.distance(cell, other) == lazy.distance(other, cell) \
            == full.distance(cell, other)


def test_a_big_kitchen_builds_only_the_rows_it_uses_and_bounded_caches():
    layout = parse_native(kitchen(100), "k100.toml")
    table = cost_table(layout)
    robot = RobotExecutor(layout, AStarPlanner(), layout.robot)
    assert sum(row is not None for row in table._goal) == 0  # nothing built up front
    cells = list(range(len(table.cells)))
    for c in cells[: BFS_CACHE + 50]:
        robot._search.distances(c, -1)
        table.distance(table.cells[c], table.cells[-1 - c])
    assert len(robot._search._dist_cache) <= BFS_CACHE
    assert len(table._dist) <= _DIST_ROWS


def test_a_trial_plays_on_the_largest_kitchen(pm, tmp_path):
    """The issue's 200x200 eval ran out of memory in the refuge search; 100x100 now plays."""
    from hrtml_core.evaluation.plan import TrialSpec
    from hrtml_core.evaluation.run import run_trial

    file = tmp_path / "k100.toml"
    file.write_text(kitchen(100))
    spec = TrialSpec(layout="size100", mode="superactive", human="sim", participant="p1",
                     seed=1, seconds=2.0, backend="rules", planner="greedy-dfs",
                     source=str(file))
    result = run_trial(spec, None, pm)
    assert result.error is None
