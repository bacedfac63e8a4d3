"""Planner figures: cost-table precompute time and query latencies on the classic layouts.

    python bench/planner_bench.py [--queries 2000] [--seed 0] [--json out.json]

For each of Overcooked-AI's five classic layouts: the time to build a fresh cost
table (median and best of several builds, ms), then p50/p99 latency (µs) of
random (cell, facing, target) queries: `CostTable.cost`, and `plan` of the
`astar` and `greedy-dfs` planners without an obstacle and with the other chef
on a random free cell. Each query is timed alone with perf_counter_ns. The
greedy planner's gap to A* (share of reachable queries where its plan is
longer) is printed too. `hrtml_figures()` returns the same figures as a dict
for the side-by-side comparison with Overcooked-AI's MotionPlanner.

Layouts come from `hrtml_core.kitchen.load_layout`, or else from the grids in
the golden Overcooked-AI trajectories. Nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import ast
import json
import random
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_plugins.planners import AStarPlanner, GreedyDFSPlanner

from hrtml_core.kitchen.actions import DIRECTIONS
from hrtml_core.kitchen.layout import Layout
from hrtml_core.planning import build_cost_table, cost_table

CLASSIC = (
    "cramped_room", "asymmetric_advantages", "coordination_ring",
    "forced_coordination", "counter_circuit",
)
GOLDEN = Path("/work/shared/golden/overcooked-ai")


def load(name: str) -> Layout:
    """The project's loader when it is there, else the grid of a golden trajectory."""
    try:
        from hrtml_core.kitchen import load_layout

        return load_layout(name)
    except ImportError:
        pass
    path = next(p for p in sorted(GOLDEN.glob(f"{name}-seed*.json")))
    grid = ast.literal_eval(json.loads(path.read_text())["layout_file"])["grid"]
    rows = [r.strip() for r in grid.strip().split("\n")]
    starts = {ch: (x, y) for y, r in enumerate(rows) for x, ch in enumerate(r) if ch in "12"}
    terrain = tuple(r.replace("1", " ").replace("2", " ") for r in rows)
    return Layout(name=name, terrain=terrain, starts=(starts["1"], starts["2"]), orders=())


def _pct(samples_ns: list[int]) -> tuple[float, float]:
    """p50 and p99 in µs."""
    s = sorted(samples_ns)
    return s[len(s) // 2] / 1e3, s[min(len(s) - 1, int(len(s) * 0.99))] / 1e3


def _time(fn, args_list) -> tuple[list[Any], tuple[float, float]]:
    out, times = [], []
    clock = time.perf_counter_ns
    for args in args_list:
        t0 = clock()
        r = fn(*args)
        times.append(clock() - t0)
        out.append(r)
    return out, _pct(times)


def layout_figures(layout: Layout, queries: int, seed: int, builds: int = 20) -> dict[str, Any]:
    build = [build_cost_table(layout).build_seconds * 1e3 for _ in range(builds)]
    table = cost_table(layout)
    rng = random.Random(seed)
    free, n_pos = layout.free_cells, len(layout.positions)
    qs = []
    for _ in range(queries):
        start = rng.choice(free)
        other = rng.choice([c for c in free if c != start] or [None])
        qs.append((start, rng.choice(DIRECTIONS), rng.randrange(n_pos), other))
    astar, greedy = AStarPlanner(), GreedyDFSPlanner()
    fig: dict[str, Any] = {
        "free_cells": len(free),
        "positions": n_pos,
        "precompute_ms_median": statistics.median(build),
        "precompute_ms_best": min(build),
    }
    _, fig["cost_us"] = _time(table.cost, [(s, f, t) for s, f, t, _ in qs])
    for label, avoid in (("", False), ("_avoid", True)):
        args = [(layout, s, f, t, o if avoid else None) for s, f, t, o in qs]
        a_plans, fig[f"astar{label}_us"] = _time(astar.plan, args)
        g_plans, fig[f"greedy{label}_us"] = _time(greedy.plan, args)
        pairs = [(a.cost, g.cost) for a, g in zip(a_plans, g_plans, strict=True) if a and g]
        fig[f"greedy{label}_longer_share"] = sum(g > a for a, g in pairs) / max(1, len(pairs))
        fig[f"greedy{label}_mean_extra"] = sum(g - a for a, g in pairs) / max(1, len(pairs))
    return fig


def hrtml_figures(queries: int = 2000, seed: int = 0) -> dict[str, dict[str, Any]]:
    """Figures per classic layout, for the comparison script to import."""
    return {name: layout_figures(load(name), queries, seed) for name in CLASSIC}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--queries", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    figs = hrtml_figures(args.queries, args.seed)
    head = (f"{'layout':<22}{'cells':>6}{'pos':>5}{'build ms':>10}  {'cost µs':>12}"
            f"  {'A* µs':>14}  {'A* avoid µs':>14}  {'greedy µs':>14}  {'greedy avoid':>14}"
            f"  {'greedy>A*':>9}")
    print(head)
    print("-" * len(head))
    for name, f in figs.items():
        def pp(key: str, f: dict = f) -> str:  # bound now, not when called
            return f"{f[key][0]:.1f}/{f[key][1]:.1f}"
        print(f"{name:<22}{f['free_cells']:>6}{f['positions']:>5}"
              f"{f['precompute_ms_median']:>10.2f}  {pp('cost_us'):>12}  {pp('astar_us'):>14}"
              f"  {pp('astar_avoid_us'):>14}  {pp('greedy_us'):>14}  {pp('greedy_avoid_us'):>14}"
              f"  {f['greedy_avoid_longer_share']:>8.1%}")
    print("latencies are p50/p99; build ms is the median of 20 fresh builds; "
          "greedy>A* = share of reachable queries (with the other chef) where greedy is longer")
    if args.json:
        args.json.write_text(json.dumps(figs, indent=2))


if __name__ == "__main__":
    main()
