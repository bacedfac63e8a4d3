"""Ask ahead, off and on, side by side: the same trials of `hrtml eval`'s design played twice.

For each trial of the plan (the layouts x modes x simulated participants `hrtml eval`
plays, same seeds and orders), the Session is played once with asking ahead off and once
on (`framework.ahead`), nothing else changed, and the script prints per layout and mode:
the mean score, the ticks the robot waited for an assignment (it had no subtask while one
was asked for it), the ticks it had no subtask at all, and the calls asked ahead (asked,
applied, discarded), then why prefetched answers were discarded. No store is written.

    .venv/bin/python bench/ask_ahead.py --llm degraded:rules
    .venv/bin/python bench/ask_ahead.py --llm local --layouts easy --modes passive,active \\
        --participants 4

With a real model (``local``) the calls' wall time is charged, so the figures move with
the machine's load: note `uptime` beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

from hrtml_core.errors import HrtmlError
from hrtml_core.evaluation.plan import participants, plan_trials
from hrtml_core.evaluation.run import open_session
from hrtml_core.framework.ahead import DISCARDED, LABEL
from hrtml_core.plugins import get_plugin_manager


def play(spec, pm, ask_ahead: bool) -> dict:
    session, _ = open_session(spec, pm, None)
    session.ahead.enabled = ask_ahead and session.ahead.enabled
    free = 0
    reasons: list[str] = []

    def on_tick(s) -> None:
        nonlocal free
        free += s.manager.assigned_to("robot") is None

    session.on_tick = on_tick
    original = session._note_call

    def note(record) -> None:
        if record.kind == LABEL and record.outcome == DISCARDED:
            reasons.append(_reason(record.error))
        original(record)

    session._note_call = note
    summary = session.run()
    return {"score": summary.score, "free": free, "reasons": reasons,
            **{k: summary.extra[k] for k in ("ahead_asked", "ahead_used", "ahead_discarded",
                                              "robot_waiting_ticks")}}


def _reason(error: str) -> str:
    why = error.split(": ", 1)[1] if ": " in error else error
    why = why.split("; ")[0]
    return re.sub(r"\d+", "N", why)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--llm", default="degraded:rules")
    ap.add_argument("--layouts", default="easy,medium,hard")
    ap.add_argument("--modes", default="inactive,passive,active,superactive,adaptive")
    ap.add_argument("--participants", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, help="also write every figure to this file")
    args = ap.parse_args()
    pm = get_plugin_manager()
    people = participants(args.participants, "sim", args.seed, pm=pm)
    plan = plan_trials(args.layouts.split(","), args.modes.split(","), people,
                       seed=args.seed, backend=args.llm)
    print(f"{len(plan)} trials x 2, --llm {args.llm}; load {os.getloadavg()[0]:.2f}",
          flush=True)
    started = time.perf_counter()
    groups: dict[tuple[str, str], dict[str, list[dict]]] = defaultdict(
        lambda: {"off": [], "on": []})
    for spec in plan:
        for label, on in (("off", False), ("on", True)):
            groups[(spec.layout, spec.mode)][label].append(play(spec, pm, on))
    print(f"{time.perf_counter() - started:.0f} s; load {os.getloadavg()[0]:.2f}")
    head = (f"{'layout':<8}{'mode':<12}{'score off':>10}{'on':>8}{'wait off':>10}{'on':>7}"
            f"{'free off':>10}{'on':>7}{'asked':>7}{'used':>6}{'dropped':>8}")
    print(head)
    reasons: Counter[str] = Counter()
    out = []
    totals = {"off": [], "on": []}
    for (layout, mode), runs in groups.items():
        row = {"layout": layout, "mode": mode}
        for label in ("off", "on"):
            rs = runs[label]
            totals[label] += rs
            row[label] = {k: statistics.mean(r[k] for r in rs) for k in
                          ("score", "robot_waiting_ticks", "free", "ahead_asked",
                           "ahead_used", "ahead_discarded")}
        for r in runs["on"]:
            reasons.update(r["reasons"])
        out.append(row)
        off, on = row["off"], row["on"]
        print(f"{layout:<8}{mode:<12}{off['score']:>10.2f}{on['score']:>8.2f}"
              f"{off['robot_waiting_ticks']:>10.1f}{on['robot_waiting_ticks']:>7.1f}"
              f"{off['free']:>10.1f}{on['free']:>7.1f}{on['ahead_asked']:>7.1f}"
              f"{on['ahead_used']:>6.1f}{on['ahead_discarded']:>8.1f}")
    mean = {label: statistics.mean(r["score"] for r in rs) for label, rs in totals.items()}
    wait = {label: statistics.mean(r["robot_waiting_ticks"] for r in rs)
            for label, rs in totals.items()}
    print(f"all: score off {mean['off']:.2f}, on {mean['on']:.2f} "
          f"({100 * mean['on'] / mean['off']:.1f} %); robot waiting ticks off "
          f"{wait['off']:.1f}, on {wait['on']:.1f}")
    print("prefetched answers discarded, why:")
    for why, n in reasons.most_common(8):
        print(f"  {n:5d}  {why}")
    if args.json:
        args.json.write_text(json.dumps({"llm": args.llm, "groups": out,
                                         "reasons": dict(reasons)}, indent=1))


if __name__ == "__main__":
    try:
        main()
    except HrtmlError as exc:  # a bad --llm, layout or mode: said, not a traceback
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
