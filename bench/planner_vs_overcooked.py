"""Planner precomputation and query latency: hrtml's cost tables vs Overcooked-AI's MotionPlanner.

    python bench/planner_vs_overcooked.py [--queries 20000] [--repeats 5] [--json out.json]

Per classic layout (each side loads the same layout-file text):

- build: Overcooked-AI 1.1.0's ``MotionPlanner(mdp, counter_goals=[])`` (in its venv,
  bench/.venv-overcooked; the constructor itself never reads or writes the pickle cache,
  only ``MotionPlanner.from_pickle_or_compute`` does, so nothing on disk is involved) vs
  hrtml's ``hrtml_core.planning.build_cost_table(layout)`` (the uncached builder behind
  ``cost_table(layout)``). Best and median of ``--repeats`` builds (hrtml: 10x as many).
- queries: random valid (start pos+orientation, goal pos+orientation) pairs drawn from the
  MotionPlanner's own plan table with a fixed seed; the very same pairs go to both sides.
  Overcooked-AI: ``get_plan(start, goal)`` (a lookup of the precomputed action plan) and
  ``min_cost_to_feature(start, [tile faced by goal])`` (the cost to interact with that tile,
  the question hrtml's table answers); hrtml: ``CostTable.cost(cell, facing, tile id)``.
  Every call timed alone with perf_counter_ns (p50/p99, timer overhead included on both
  sides and printed; the best of 3 rounds by p50), plus the mean over a batch.
- check: hrtml's cost + 1 (the interact) must equal ``min_cost_to_feature`` on the pairs.

If ``bench/planner_bench.py`` (hrtml's own planner benchmark) is importable, its
``hrtml_figures()`` are printed too. Figures only: nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import gc
import json
import platform
import statistics
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR))

from overcooked_env import (
    CLASSIC_LAYOUTS,
    ensure_venv,
    layout_text,
    run_worker,
    venv_versions,
)

WORKER = BENCH_DIR / "_overcooked_worker.py"
TARGET_BUILD_MS = 50.0
QUERY_ROUNDS = 3  # same as in _overcooked_worker.py


def percentile(sorted_values: list[float], q: float) -> float:
    k = (len(sorted_values) - 1) * q
    f = int(k)
    c = min(f + 1, len(sorted_values) - 1)
    return sorted_values[f] + (sorted_values[c] - sorted_values[f]) * (k - f)


def timer_overhead_ns() -> float:
    timer = time.perf_counter_ns
    samples = []
    for _ in range(20000):
        t0 = timer()
        samples.append(timer() - t0)
    samples.sort()
    return percentile(samples, 0.5)


def hrtml_side(name: str, text: str, oc: dict, repeats: int) -> dict[str, Any]:
    from hrtml_core.kitchen.layout_overcooked import parse_overcooked
    from hrtml_core.planning import build_cost_table

    layout = parse_overcooked(text, f"{name}.layout", name)
    build_cost_table(layout)  # warm-up (imports, caches on the layout object)
    builds = []
    table = None
    for _ in range(repeats):
        table = None
        gc.collect()
        t0 = time.perf_counter()
        table = build_cost_table(layout)
        builds.append(time.perf_counter() - t0)

    pos_id = {p.cell: p.id for p in layout.positions}
    queries = []
    for sx, sy, sdx, sdy, gx, gy, gdx, gdy in oc["pairs"]:
        queries.append(((sx, sy), (sdx, sdy), pos_id[(gx + gdx, gy + gdy)]))
    cost = table.cost
    for cell, facing, target in queries[:1000]:  # warm-up
        cost(cell, facing, target)
    timer = time.perf_counter_ns
    rounds = []
    for _ in range(QUERY_ROUNDS):  # keep the round with the lowest median, as the worker does
        lat = []
        for cell, facing, target in queries:
            t0 = timer()
            cost(cell, facing, target)
            lat.append(timer() - t0)
        lat.sort()
        rounds.append(lat)
    lat = min(rounds, key=lambda r: percentile(r, 0.5))
    t0 = time.perf_counter()
    for cell, facing, target in queries:
        cost(cell, facing, target)
    batch = time.perf_counter() - t0

    # Cross-check against Overcooked-AI's min_cost_to_feature (which counts the interact).
    mismatches = []
    for i, expected in enumerate(oc["feature_costs"]):
        got = cost(*queries[i])
        got = float("inf") if got is None else got + 1
        if got != expected:
            mismatches.append({"pair": oc["pairs"][i], "hrtml+1": got, "overcooked": expected})
    return {
        "build_times_s": builds,
        "build_best_s": min(builds),
        "build_median_s": statistics.median(builds),
        "n_cells": len(layout.free_cells),
        "n_targets": len(layout.positions),
        "query": {"p50_ns": percentile(lat, 0.5), "p99_ns": percentile(lat, 0.99),
                  "mean_batch_ns": batch / len(queries) * 1e9},
        "checked": len(oc["feature_costs"]),
        "mismatches": mismatches[:5],
        "n_mismatches": len(mismatches),
    }


def planner_bench_figures() -> tuple[Any, str | None]:
    """hrtml's own figures from bench/planner_bench.py, if it is there and works."""
    if not (BENCH_DIR / "planner_bench.py").exists():
        return None, "bench/planner_bench.py is not there"
    try:
        import planner_bench  # type: ignore[import-not-found]

        return planner_bench.hrtml_figures(), None
    except Exception as exc:  # noqa: BLE001 - someone else's benchmark: report, go on
        return None, f"bench/planner_bench.py failed: {type(exc).__name__}: {exc}"


def print_planner_bench(figures: dict, oc: dict, layouts: list[str]) -> None:
    """Side by side: bench/planner_bench.py's hrtml_figures() next to the Overcooked figures."""

    def pp(f: dict, key: str) -> str:
        v = f.get(key)
        return f"{v[0]:.2f}/{v[1]:.2f}" if isinstance(v, (list, tuple)) and len(v) == 2 else "-"

    print("With hrtml's own figures (bench/planner_bench.py hrtml_figures(): its layouts, its "
          "random queries; latencies p50/p99 in µs)")
    cols = (("cost_us", "hrtml cost"), ("astar_us", "A* plan"), ("astar_avoid_us", "A* avoid"),
            ("greedy_us", "greedy plan"), ("greedy_avoid_us", "greedy avoid"))
    head = (f"{'layout':<22} {'MP build ms':>11} {'hrtml ms':>9} {'speed-up':>9} "
            f"{'OC get_plan':>12} " + " ".join(f"{label:>12}" for _, label in cols))
    print(head)
    print("-" * len(head))
    for n in layouts:
        f = figures.get(n)
        if not isinstance(f, dict):
            print(f"{n:<22} (not in hrtml_figures())")
            continue
        o = oc[n]
        gp = o["queries"]["get_plan"]
        build = f.get("precompute_ms_median")
        speed = f"{o['build_best_s'] * 1e3 / build:>8.0f}x" if build else f"{'-':>9}"
        print(f"{n:<22} {o['build_best_s'] * 1e3:>11.1f} "
              f"{build if build is not None else float('nan'):>9.3f} {speed} "
              f"{gp['p50_ns'] / 1e3:>5.2f}/{gp['p99_ns'] / 1e3:<6.2f} "
              + " ".join(f"{pp(f, key):>12}" for key, _ in cols))
    print("-" * len(head))
    print("hrtml ms = median of planner_bench's fresh cost-table builds; MP build = best "
          "MotionPlanner build. OC get_plan looks up a plan precomputed at build time; hrtml's "
          "A* / greedy-dfs plan on the fly from the cost table ('avoid': around the other chef).")
    shares = "; ".join(f"{n} {f.get('greedy_avoid_longer_share', float('nan')):.1%}"
                       for n, f in figures.items() if isinstance(f, dict))
    print(f"greedy plan longer than A* (with the other chef), share of queries: {shares}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=20_000, help="query pairs per layout")
    parser.add_argument("--repeats", type=int, default=5,
                        help="MotionPlanner builds per layout (hrtml builds: 10x as many)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--layouts", nargs="+", default=list(CLASSIC_LAYOUTS))
    parser.add_argument("--json", type=Path, help="also write all figures to this JSON file")
    parser.add_argument("--no-planner-bench", action="store_true",
                        help="skip bench/planner_bench.py's hrtml_figures()")
    ns = parser.parse_args(argv)

    ensure_venv()
    texts = {name: layout_text(name) for name in ns.layouts}
    with tempfile.TemporaryDirectory(prefix="hrtml-bench-") as tmpdir:
        job = Path(tmpdir) / "planner.json"
        job.write_text(json.dumps({
            "layouts": [{"name": n, "layout_file": texts[n]} for n in ns.layouts],
            "repeats": ns.repeats, "n_queries": ns.queries, "seed": ns.seed, "n_check": 5000,
        }))
        print(f"Overcooked-AI: MotionPlanner x {ns.repeats} and {ns.queries:,} queries per "
              "layout ...", file=sys.stderr, flush=True)
        oc_all = run_worker(WORKER, ["planner", str(job)], verbose=True)
    oc = oc_all["layouts"]
    hr = {name: hrtml_side(name, texts[name], oc[name], ns.repeats * 10) for name in ns.layouts}
    hr_timer = timer_overhead_ns()

    versions = venv_versions()
    print("Planner precomputation and queries: hrtml cost tables vs Overcooked-AI MotionPlanner")
    print(f"hrtml: Python {platform.python_version()}; Overcooked-AI {versions.get('overcooked-ai')}"
          f" (numpy {versions.get('numpy')}, scipy {versions.get('scipy')}) in "
          f"bench/.venv-overcooked; {datetime.now(UTC):%Y-%m-%d}, "
          f"{platform.machine()}, {_cores()} cores")
    print()
    print(f"Build (best of {ns.repeats} for MotionPlanner, of {ns.repeats * 10} for hrtml; "
          f"median in brackets)")
    head = (f"{'layout':<22} {'states':>6} {'goals':>5} {'plans':>6} "
            f"{'MotionPlanner ms':>22} {'hrtml cost table ms':>22} {'speed-up':>9}")
    print(head)
    print("-" * len(head))
    for n in ns.layouts:
        o, h = oc[n], hr[n]
        print(f"{n:<22} {o['n_start_states']:>6} {o['n_goal_states']:>5} {o['n_plans']:>6} "
              f"{o['build_best_s'] * 1e3:>10.1f} ({o['build_median_s'] * 1e3:>8.1f}) "
              f"{h['build_best_s'] * 1e3:>10.3f} ({h['build_median_s'] * 1e3:>8.3f}) "
              f"{o['build_best_s'] / h['build_best_s']:>8.0f}x")
    print("-" * len(head))
    worst = max(ns.layouts, key=lambda n: hr[n]["build_median_s"])
    print(f"slowest hrtml cost table build (median): {hr[worst]['build_median_s'] * 1e3:.3f} ms "
          f"({worst}); target < {TARGET_BUILD_MS:.0f} ms per layout")
    print()
    print(f"Query latency, ns per call, p50 / p99 over {ns.queries:,} random valid pairs, best of "
          f"{QUERY_ROUNDS} rounds "
          f"(timer overhead: Overcooked side {oc_all['timer_overhead_ns_p50']:.0f} ns, "
          f"hrtml side {hr_timer:.0f} ns)")
    head = (f"{'layout':<22} {'OC get_plan':>15} {'OC min_cost_to_feat':>21} "
            f"{'hrtml cost':>15} {'ratio p50':>10}  cost check")
    print(head)
    print("-" * len(head))
    for n in ns.layouts:
        gp, mc, hq = oc[n]["queries"]["get_plan"], oc[n]["queries"]["min_cost_to_feature"], \
            hr[n]["query"]
        check = (f"{hr[n]['checked']} agree" if not hr[n]["n_mismatches"]
                 else f"{hr[n]['n_mismatches']}/{hr[n]['checked']} DIFFER, "
                 f"e.g. {hr[n]['mismatches'][0]}")
        print(f"{n:<22} {gp['p50_ns']:>7.0f} /{gp['p99_ns']:>6.0f} "
              f"{mc['p50_ns']:>11.0f} /{mc['p99_ns']:>7.0f} "
              f"{hq['p50_ns']:>7.0f} /{hq['p99_ns']:>6.0f} "
              f"{mc['p50_ns'] / hq['p50_ns']:>9.1f}x  {check}")
    print("-" * len(head))
    print("ratio p50 = Overcooked-AI min_cost_to_feature p50 / hrtml cost p50 (same question: "
          "the cost to interact with a tile). get_plan is a dict lookup of a precomputed plan.")
    print("batch means, ns per call (get_plan / min_cost_to_feature / hrtml cost): " + "; ".join(
        f"{n} {oc[n]['queries']['get_plan']['mean_batch_ns']:.0f}/"
        f"{oc[n]['queries']['min_cost_to_feature']['mean_batch_ns']:.0f}/"
        f"{hr[n]['query']['mean_batch_ns']:.0f}" for n in ns.layouts))

    figures, why_not = (None, "skipped") if ns.no_planner_bench else planner_bench_figures()
    print()
    if figures is not None:
        print_planner_bench(figures, oc, ns.layouts)
    else:
        print(f"(no hrtml_figures(): {why_not})")

    if ns.json:
        for n in ns.layouts:
            oc[n] = {k: v for k, v in oc[n].items()
                     if k not in ("pairs", "plan_costs", "feature_costs")}
        ns.json.write_text(json.dumps({
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "queries": ns.queries, "repeats": ns.repeats, "seed": ns.seed,
            "overcooked_versions": versions, "overcooked": oc, "hrtml": hr,
            "planner_bench": figures,
        }, indent=2, default=str))
    return 0


def _cores() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


if __name__ == "__main__":
    raise SystemExit(main())
