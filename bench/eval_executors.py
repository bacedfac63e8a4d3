"""Executors and store size: the default `hrtml eval` on the local executor and on local Ray.

    python bench/eval_executors.py [--participants 16] [--workers 2] [--dir /tmp]
                                   [--skip-full] [--json out.json]

The default design (5 feedback modes x 3 layouts x 16 simulated participants = 240 trials,
rules backend) is run three times, each into a fresh store, one after the other in this
process so the figures are side by side under the same load:

1. the ``local`` executor (a process pool of `--workers`), calls stored compact (the default);
2. the ``local`` executor with `--store-calls full` (every call's text inline, as every
   store was before schema 6), then a copy compacted by `Store.compact_calls`;
3. the ``ray`` executor on a Ray instance it starts here (`--workers` CPUs), compact too.

It prints each run's wall time (Ray's start-up included, as a user waits for it), the
ratio to the local run, the load average before each run, and the store sizes (file and
`backend_calls` + `call_texts` pages): full, compacted, and compact as written. Results
of runs 1 and 3 are checked to be the same trial by trial (score, soups, ticks).
Nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_core import evaluation as ev
from hrtml_core.plugins import HrtmlPluginManager, get_plugin_manager
from hrtml_core.store import Store


def _plan(participants: int, pm: HrtmlPluginManager) -> list[ev.TrialSpec]:
    modes, _ = ev.check_names(list(ev.DEFAULT_LAYOUTS), list(ev.DEFAULT_MODES), "sim",
                              "rules", "greedy-dfs", pm=pm, skip_missing_modes=True)
    people = ev.participants(participants, "sim", 0, pm=pm)
    return ev.plan_trials(list(ev.DEFAULT_LAYOUTS), modes, people, seed=0, backend="rules",
                          planner="greedy-dfs")


def _settle(db: Path) -> None:
    """Checkpoint the WAL into the file, so its size is the store's size."""
    with Store(db) as store:
        store._conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")


def _sizes(db: Path) -> dict[str, float]:
    """MB of the file, and of the pages of the call tables (dbstat, where SQLite has it)."""
    _settle(db)
    out = {"file_mb": round(db.stat().st_size / 1e6, 2)}
    conn = sqlite3.connect(db)
    try:
        pages = dict(conn.execute("SELECT name, sum(pgsize) FROM dbstat GROUP BY name"))
        out["backend_calls_mb"] = round(pages.get("backend_calls", 0) / 1e6, 2)
        out["call_texts_mb"] = round(pages.get("call_texts", 0) / 1e6, 2)
        out["graph_revisions_mb"] = round(pages.get("graph_revisions", 0) / 1e6, 2)
        out["calls"] = conn.execute("SELECT count(*) FROM backend_calls").fetchone()[0]
    except sqlite3.OperationalError:  # no dbstat in this SQLite
        pass
    finally:
        conn.close()
    return out


def _results(db: Path) -> dict[str, tuple[int, int | None, int]]:
    with Store(db, readonly=True) as store:
        return {t.settings_key: (t.score, t.soups, t.ticks_done) for t in store.trials()
                if t.status == "finished"}


def _one(name: str, plan: list[ev.TrialSpec], db: Path, pm: HrtmlPluginManager,
         executor: Any, store_calls: str) -> dict[str, Any]:
    load = os.getloadavg()[0]
    started = time.perf_counter()
    run = ev.run_eval(plan, db, pm=pm, executor=executor,
                      store_calls=store_calls)  # type: ignore[arg-type]
    seconds = time.perf_counter() - started
    assert not run.failed, run.failed[:3]
    return {"run": name, "trials": run.ran, "seconds": round(seconds, 2),
            "trials_per_s": round(run.ran / seconds, 2), "load_before": round(load, 2),
            "workers": run.workers, "store_calls": store_calls, **_sizes(db)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--participants", type=int, default=ev.DEFAULT_PARTICIPANTS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip-full", action="store_true",
                        help="skip run 3 (the full store and its compacted copy)")
    parser.add_argument("--dir", default=None, help="where the temporary stores go")
    parser.add_argument("--json", default=None, help="write every figure to this file")
    args = parser.parse_args()

    pm = get_plugin_manager()
    plan = _plan(args.participants, pm)
    options = ev.ExecutorOptions(workers=args.workers)
    runs: list[dict[str, Any]] = []
    by: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        folder = Path(tmp)
        # Ray last: the local pool forks, which is best done before Ray's threads exist.
        configs = [("local", "local", "compact")]
        if not args.skip_full:
            configs.append(("local, full calls", "local", "full"))
        configs.append(("ray", "ray", "compact"))
        for label, executor, calls in configs:
            db = folder / f"{executor}-{calls}.db"
            runs.append(_one(label, plan, db, pm, ev.build_executor(executor, options, pm),
                             calls))
            runs[-1]["db"] = db
            r = runs[-1]
            by[label] = r
            print(f"{label:<18} {r['trials']} trials in {r['seconds']:7.2f} s = "
                  f"{r['trials_per_s']:6.2f} trials/s ({r['workers']} workers; load before "
                  f"{r['load_before']:.1f} on {os.cpu_count()} CPUs); store "
                  f"{r['file_mb']} MB", flush=True)
        local, ray = by["local"], by["ray"]
        same = _results(local["db"]) == _results(ray["db"])
        print(f"\nray / local wall time: {ray['seconds'] / local['seconds']:.2f} "
              f"(the same results trial by trial: {same})")
        if not args.skip_full:
            full_run = by["local, full calls"]
            full = full_run["db"]
            compacted = folder / "compacted.db"
            shutil.copy(full, compacted)
            started = time.perf_counter()
            with Store(compacted) as store:
                changed = store.compact_calls()
            after = {"run": "compacted copy of the full store", "rows": changed,
                     "seconds": round(time.perf_counter() - started, 2), **_sizes(compacted)}
            runs.append(after)
            print("\nstore (MB)           file   backend_calls  call_texts  graph_revisions")
            for label, r in (("full calls", full_run), ("compacted", after),
                             ("compact as written", local)):
                print(f"{label:<19} {r['file_mb']:6.2f} {r.get('backend_calls_mb', 0):15.2f} "
                      f"{r.get('call_texts_mb', 0):11.2f} {r.get('graph_revisions_mb', 0):16.2f}")
            print(f"compact / full: {local['file_mb'] / full_run['file_mb']:.2f} "
                  f"({full_run.get('calls', '?')} calls; compacting took {after['seconds']} s)")
    if args.json:
        for r in runs:
            r.pop("db", None)
        Path(args.json).write_text(json.dumps({"runs": runs}, indent=2))


if __name__ == "__main__":
    main()
