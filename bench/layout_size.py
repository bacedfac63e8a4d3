"""Kitchen size: time and peak memory of a 10-s eval trial as the kitchen grows.

    python bench/layout_size.py [--sizes 20,40,80,100] [--seconds 10] [--modes passive,superactive]
                                [--json out.json]

For each size N it writes an N x N kitchen (`kitchen(N)`: counters all round
with the stations on the border, and counter islands every fourth row that
leave one-cell-wide passages at both ends, so the robot meets the human in
corridors and has to look for refuges), then plays one trial per mode of
`--seconds` (40 ticks for 10 s) with the simulated human, the rules backend
and the greedy-DFS planner, as `hrtml eval` does (`run_trial`, no store).
Each trial runs in a fresh process so that its peak memory (`ru_maxrss`) is
its own. Printed per trial: free cells, the cost table's build time, the
trial's wall time, time per tick (wall minus the table, over the ticks), and
the process's peak RSS. The largest accepted size is `MAX_GRID_SIDE`.
Nothing asserts on a timing.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def kitchen(n: int) -> str:
    """An n x n TOML kitchen with corridors (n >= 8)."""
    rows = [["X"] * n] + [["X"] + [" "] * (n - 2) + ["X"] for _ in range(n - 2)] + [["X"] * n]
    rows[0][2] = rows[0][n - 3] = "P"
    rows[2][0] = rows[n - 1][n // 2] = "O"
    rows[2][n - 1] = "D"
    rows[n - 3][n - 1] = "S"
    for y in range(4, n - 3, 4):
        for x in range(2, n - 2):
            rows[y][x] = "X"
    rows[1][1], rows[1][3] = "1", "2"
    grid = "\n".join("".join(r) for r in rows)
    return (f'name = "size{n}"\ngrid = """\n{grid}\n"""\n[rules]\nsoup_value = 20\n'
            '[[orders]]\ningredients = ["onion", "onion", "onion"]\n')


def _child(path: str, mode: str, seconds: float) -> dict[str, Any]:
    """One trial in this (fresh) process; its figures as a dict."""
    import resource
    import time

    from hrtml_core.evaluation.plan import TrialSpec
    from hrtml_core.evaluation.run import run_trial
    from hrtml_core.kitchen.layout_files import load_layout
    from hrtml_core.planning.costs import cost_table
    from hrtml_core.plugins import get_plugin_manager

    pm = get_plugin_manager()
    layout = load_layout(path)
    t0 = time.perf_counter()
    cost_table(layout)
    table_s = time.perf_counter() - t0
    spec = TrialSpec(layout=layout.name, mode=mode, human="sim", participant="p1", seed=1,
                     seconds=seconds, backend="rules", planner="greedy-dfs", source=path)
    t0 = time.perf_counter()
    result = run_trial(spec, None, pm)
    wall = time.perf_counter() - t0
    ticks = round(seconds / layout.trial.tick_seconds)
    return {"size": layout.width, "cells": len(layout.free_cells), "mode": mode,
            "table_s": table_s, "trial_s": wall, "tick_ms": 1000 * wall / ticks,
            "score": result.score, "error": result.error,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main() -> None:
    from hrtml_core.kitchen.layout import MAX_GRID_SIDE

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default=f"20,40,80,{MAX_GRID_SIDE}")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--modes", default="passive,superactive")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_child(args.child[0], args.child[1], float(args.child[2]))))
        return
    rows = []
    print(f"{'size':>8} {'cells':>6} {'mode':<12} {'table s':>8} {'trial s':>8} "
          f"{'ms/tick':>8} {'peak MB':>8} score")
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(s) for s in args.sizes.split(",")):
            path = Path(tmp) / f"size{n}.toml"
            path.write_text(kitchen(n))
            for mode in args.modes.split(","):
                out = subprocess.run([sys.executable, __file__, "--child", str(path), mode,
                                      str(args.seconds)], capture_output=True, text=True,
                                     check=False)
                if out.returncode != 0:
                    print(f"{n}x{n} {mode}: failed: {out.stderr.strip().splitlines()[-1:]}")
                    continue
                row = json.loads(out.stdout)
                rows.append(row)
                print(f"{n:>4}x{n:<3} {row['cells']:>6} {mode:<12} {row['table_s']:>8.2f} "
                      f"{row['trial_s']:>8.2f} {row['tick_ms']:>8.1f} {row['peak_mb']:>8.0f} "
                      f"{row['score']}{' ' + row['error'] if row['error'] else ''}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
