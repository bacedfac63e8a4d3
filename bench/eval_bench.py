"""Evaluation figures: the default `hrtml eval` design, timed end to end.

    python bench/eval_bench.py [--workers 2,1] [--contexts fork,spawn] [--participants 16]
                               [--repeats 1] [--store-ab] [--dir /tmp] [--json out.json]

The default design is 5 feedback modes x 3 layouts x 16 simulated
participants (`--humans sim`) = 240 trials of 60 s (240 ticks each), rules
backend, greedy-DFS planner. Each configuration runs into its own fresh
store in a temporary directory (so nothing is skipped), timed from planning
to the last trial written (the pool's start-up included). `--store-ab` adds
a run at the first worker count where each tick is written as it comes
(Store(commit_every=50) holding SQLite's write lock across 50 ticks of
compute) instead of buffered and written in one burst, to show why the
buffer is there. It prints trials/s, total seconds and the per-layout,
per-mode table of the first run, with the CPU seconds used (this process
and its workers) and the load average before each run: on a busy machine
wall time says little, CPU time still does. Nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_core import evaluation as ev
from hrtml_core.evaluation import run as ev_run
from hrtml_core.plugins import HrtmlPluginManager, get_plugin_manager
from hrtml_core.report import fmt


class _Direct(ev.EvalSink):
    """The A/B variant: no buffer, every tick straight into Store(commit_every=50)."""

    def record_tick(self, trial_id: int, record: Any) -> None:
        self.store.record_tick(trial_id, record)


def _plan(args: argparse.Namespace, pm: HrtmlPluginManager) -> list[ev.TrialSpec]:
    modes, _ = ev.check_names(args.layouts, args.modes, args.humans, "rules", "greedy-dfs",
                              pm=pm, skip_missing_modes=True)
    people = ev.participants(args.participants, args.humans, args.seed, pm=pm)
    return ev.plan_trials(args.layouts, modes, people, seed=args.seed, backend="rules",
                          planner="greedy-dfs")


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its reaped children (the pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _one(args: argparse.Namespace, workers: int, context: str, direct: bool,
         folder: Path) -> dict[str, Any]:
    folder.mkdir(exist_ok=True)
    db = folder / f"eval-{workers}-{context}-{'direct' if direct else 'buffered'}.db"
    saved = ev_run.EvalSink
    if direct:
        ev_run.EvalSink = _Direct  # type: ignore[misc]  # fork: the workers inherit it
    load = os.getloadavg()[0]
    try:
        cpu = _cpu_seconds()
        started = time.perf_counter()
        pm = get_plugin_manager()
        plan = _plan(args, pm)
        run = ev.run_eval(plan, db, pm=pm, workers=workers, context=context)
        total = time.perf_counter() - started
        cpu = _cpu_seconds() - cpu
    finally:
        ev_run.EvalSink = saved  # type: ignore[misc]
    assert not run.failed, run.failed[:3]
    return {"workers": workers, "context": context,
            "store": "direct" if direct else "buffered", "trials": run.ran,
            "seconds": round(total, 2), "trials_per_s": round(run.ran / total, 2),
            "cpu_seconds": round(cpu, 2), "load_before": round(load, 2),
            "db": str(db), "trial_ids": run.trial_ids}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--workers", default="2,1", help="worker counts to time (comma list)")
    parser.add_argument("--contexts", default="fork,spawn",
                        help="start methods to time at the first worker count")
    parser.add_argument("--participants", type=int, default=16)
    parser.add_argument("--layouts", default=",".join(ev.DEFAULT_LAYOUTS))
    parser.add_argument("--modes", default=",".join(ev.DEFAULT_MODES))
    parser.add_argument("--humans", default="sim")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=1,
                        help="run the configurations this many times, interleaved; the "
                             "median is reported (a shared machine is noisy)")
    parser.add_argument("--store-ab", action="store_true",
                        help="also time unbuffered tick writes (first worker count, fork)")
    parser.add_argument("--dir", default=None, help="where the temporary stores go")
    parser.add_argument("--json", default=None, help="write every figure to this file")
    args = parser.parse_args()
    args.layouts = [x for x in args.layouts.split(",") if x]
    args.modes = [x for x in args.modes.split(",") if x]
    workers = [int(x) for x in args.workers.split(",") if x]
    contexts = [x for x in args.contexts.split(",") if x]

    runs: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        folder = Path(tmp)
        configs = [(workers[0], c, False) for c in contexts]
        configs += [(w, contexts[0], False) for w in workers[1:]]
        if args.store_ab:
            configs.append((workers[0], "fork", True))
        configs = [c for c in configs if not (c[0] == 1 and c[1] != contexts[0])]
        for repeat in range(args.repeats):
            for w, c, direct in configs:
                result = _one(args, w, c, direct, folder / str(repeat))
                result["repeat"] = repeat
                runs.append(result)
                print(f"workers={w} context={c:<5} store={result['store']:<8} "
                      f"{result['trials']} trials in {result['seconds']:6.2f} s = "
                      f"{result['trials_per_s']:6.2f} trials/s  (CPU "
                      f"{result['cpu_seconds']:.1f} s, load before "
                      f"{result['load_before']:.1f} on {os.cpu_count()} CPUs)", flush=True)
        if args.repeats > 1:
            print("\nmedian of", args.repeats, "runs:")
            for w, c, direct in configs:
                mine = [r for r in runs if (r["workers"], r["context"], r["store"]) ==
                        (w, c, "direct" if direct else "buffered")]
                wall = statistics.median(r["seconds"] for r in mine)
                cpu = statistics.median(r["cpu_seconds"] for r in mine)
                print(f"workers={w} context={c:<5} store={'direct' if direct else 'buffered':<8} "
                      f"{wall:6.2f} s = {mine[0]['trials'] / wall:6.2f} trials/s  "
                      f"(CPU {cpu:.1f} s; fastest {min(r['seconds'] for r in mine):.2f} s)")
        first = runs[0]
        rows = ev.summarize(ev.trial_metrics(first["db"], first["trial_ids"]))
    print()
    print(f"{'layout':<8} {'mode':<12} {'n':>3} {'score':>7} {'sd':>6} {'soups':>6} "
          f"{'msgs':>6} {'reading':>8} {'fallbacks':>9}  sub-modes")
    for r in rows:
        share = ", ".join(f"{k} {v:.0%}" for k, v in r["mode_share"].items()) \
            if list(r["mode_share"]) != [r["mode"]] else ""
        print(f"{r['layout']:<8} {r['mode']:<12} {r['trials']:>3} {fmt(r['score_mean']):>7} "
              f"{fmt(r['score_sd']):>6} {fmt(r['soups_mean'], 2):>6} "
              f"{fmt(r['robot_messages_mean']):>6} {fmt(r['reading_ticks_mean']):>8} "
              f"{fmt(r['fallbacks_mean'], 2):>9}  {share}")
    if args.json:
        for r in runs:
            r.pop("trial_ids"), r.pop("db")
        Path(args.json).write_text(json.dumps({"runs": runs, "summary": rows}, indent=2))


if __name__ == "__main__":
    main()
