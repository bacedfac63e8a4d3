"""Store figures: `Store.record_tick` throughput on a file in WAL mode.

    python bench/store_bench.py [--ticks 20000] [--dir /tmp] [--json out.json]

Each tick carries two kitchen events (as a busy tick of the game does). For
commit_every 1 (the crash guarantee: one commit per tick) and 50 (batched,
for evaluation) it prints ticks/s and µs per tick, for `record_tick` alone
(the records built beforehand) and for building the pydantic `TickRecord`
plus `record_tick` (what a game loop pays). The store file is written in a
fresh temporary directory under --dir (default: the system's), so the
figures depend on that disk. Nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_core.store import EventRow, Store, TickRecord, TrialInfo

INFO = TrialInfo(layout="cramped_room", mode="passive", backend="rules", planner="astar",
                 human="greedy", seed=0, seconds=60.0, ticks_planned=0)


def make_record(tick: int) -> TickRecord:
    return TickRecord(
        tick=tick, robot_action="interact", human_action="up", reward=0, score=tick,
        events=[EventRow(kind="picked", chef=0, position=3, item="onion"),
                EventRow(kind="added_to_pot", chef=1, position=7, item="onion",
                         ingredients=["onion", "onion"])])


def run(directory: Path, ticks: int, commit_every: int, build: bool) -> dict[str, Any]:
    path = directory / f"bench-{commit_every}-{int(build)}.db"
    records = None if build else [make_record(t) for t in range(ticks)]
    with Store(path, commit_every=commit_every) as store:
        trial = store.start_trial(INFO)
        start = time.perf_counter()
        if records is None:
            for t in range(ticks):
                store.record_tick(trial, make_record(t))
        else:
            for record in records:
                store.record_tick(trial, record)
        store.flush()
        elapsed = time.perf_counter() - start
        assert len(store.ticks(trial)) == ticks
    return {"commit_every": commit_every, "includes_build": build, "ticks": ticks,
            "seconds": round(elapsed, 4), "ticks_per_s": round(ticks / elapsed),
            "us_per_tick": round(elapsed / ticks * 1e6, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=20000)
    parser.add_argument("--dir", type=Path, default=None)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    results = []
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        for commit_every in (1, 50):
            for build in (False, True):
                results.append(run(Path(tmp), args.ticks, commit_every, build))
    print(f"record_tick, 2 events per tick, {args.ticks} ticks, WAL + synchronous=NORMAL")
    print(f"{'commit_every':>12} {'what':<24} {'ticks/s':>10} {'µs/tick':>9}")
    for r in results:
        what = "build + record_tick" if r["includes_build"] else "record_tick"
        print(f"{r['commit_every']:>12} {what:<24} {r['ticks_per_s']:>10} {r['us_per_tick']:>9}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
