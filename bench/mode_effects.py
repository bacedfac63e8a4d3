"""Where the time goes, per layout and feedback mode: the view behind an eval's score table.

Reads an `hrtml eval` store (nothing is played): the simulated person's own counts
(`human:` trial metrics, plugins/humans/time_use.py) and the robot's actions (the
`ticks` table). Per layout x mode it prints the mean per trial of

- the score, and the person's seconds reading/typing, thinking, re-planning after a
  contradicting instruction, between key presses (pace), lost (idle; idle while a pot
  cooks), wandering, blocking, fetching a wrong ingredient, on a step the robot was on
  too (duplicate), on a step of their own (working), and waiting for an answer that
  never came (wait: the chat closed);
- the robot's still share, and the ticks it stood still next to the person;
- the advice: instructions heard / followed / right / came to nothing / misleading /
  contradicting their step; suggestions heard / accepted / useless; requests for help;
  messages they wanted to send and got no answer to (unans).

    python bench/mode_effects.py /tmp/people-0.db [--json FILE]
    python bench/mode_effects.py --study /tmp/s0.db /tmp/s3.db ...

`--study` prints instead the view the issue's targets are stated in, per store and
pooled over the stores given (one seed each): the layout means over the four fixed
agents, their ratios to easy, every ordering of HRT-ML's text with its margin
(`hrtml_core/evaluation/hrtml_study.toml`), and adaptive minus the best fixed mode,
paired per participant with a 95 % t interval.

Only trials whose human model reports its time (the `sim`) count in the person's columns.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import statistics
import sys
from collections import defaultdict
from pathlib import Path

from hrtml_core.evaluation.calibrate import AGENTS, figures, load_targets
from hrtml_core.evaluation.metrics import TrialMetrics, paired_comparison, trial_metrics
from hrtml_core.store.schema import StoreError

MODES = ("inactive", "passive", "active", "superactive", "adaptive")
LAYOUTS = ("tutorial", "easy", "medium", "hard")
TIME = ("reading", "thinking", "replanning", "pace", "idle", "idle_pot", "wander", "block",
        "wrong_ingredient", "duplicate", "working", "waiting")
ADVICE = ("instructions", "followed", "right", "came_to_nothing", "misleading",
          "contradicted", "suggestions", "accepted", "useless", "help_asked", "lost_track",
          "missed", "decisions", "routine", "unanswered")
SHORT = {"reading": "read", "thinking": "think", "replanning": "replan", "idle_pot": "idle@pot",
         "wrong_ingredient": "wrongI", "duplicate": "dup", "working": "work",
         "instructions": "instr", "followed": "foll", "came_to_nothing": "nothing",
         "misleading": "mislead", "contradicted": "contra", "suggestions": "sugg",
         "accepted": "acc", "useless": "useless", "help_asked": "help",
         "lost_track": "lost", "missed": "missed", "waiting": "wait", "unanswered": "unans",
         "decisions": "decide",
         "blocking_robot": "robot_by_me", "blocked_by_robot": "me_by_robot"}


def _rank(value: str, order: tuple[str, ...]) -> tuple[int, str]:
    return (order.index(value), "") if value in order else (len(order), value)


def effects(db: str | Path) -> list[dict[str, float | str | int]]:
    """One row per (layout, mode): mean per finished trial of every figure above."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    trials = con.execute("SELECT id, layout, mode, settings_json, score FROM trials "
                         "WHERE status = 'finished'").fetchall()
    metrics: dict[int, dict[str, float]] = defaultdict(dict)
    for tid, name, value in con.execute("SELECT trial_id, name, value FROM trial_metrics "
                                        "WHERE name LIKE 'human:%'"):
        metrics[tid][name[len("human:"):]] = float(value)
    robot = {tid: (still, n) for tid, still, n in con.execute(
        "SELECT trial_id, SUM(robot_action = 'stay'), COUNT(*) FROM ticks GROUP BY trial_id")}
    con.close()
    groups: dict[tuple[str, str], list[dict[str, float]]] = defaultdict(list)
    for tid, layout, mode, settings, score in trials:
        tick_s = json.loads(settings).get("extra", {}).get("tick_seconds") or 0.25
        row: dict[str, float] = {"score": float(score)}
        still, n = robot.get(tid, (0, 0))
        row["robot_still"] = still / n if n else float("nan")
        m = metrics.get(tid)
        if m:
            for k in TIME:
                row[k] = m.get(f"tick_{k}", 0.0) * tick_s
            row["blocking_robot"] = m.get("blocking_robot", 0.0) * tick_s
            row["blocked_by_robot"] = m.get("blocked_by_robot", 0.0) * tick_s
            for k in ADVICE:
                row[k] = m.get(k, 0.0)
        groups[(layout, mode)].append(row)
    out = []
    for (layout, mode), rows in sorted(groups.items(), key=lambda kv: (
            _rank(kv[0][0], LAYOUTS), _rank(kv[0][1], MODES))):
        keys = sorted({k for r in rows for k in r})
        out.append({"layout": layout, "mode": mode, "trials": len(rows), **{
            k: round(statistics.fmean(r[k] for r in rows if k in r), 2) for k in keys}})
    return out


def study(metrics: list[TrialMetrics]) -> dict:
    """The targets' view of some trials: means, ratios, ordering margins, adaptive - best."""
    targets = load_targets()
    scores: dict[tuple[str, str], list[float]] = defaultdict(list)
    for m in metrics:
        scores[(m.layout, m.mode)].append(float(m.score))
    if not all((lay, a) in scores for lay in targets.layouts for a in AGENTS):
        raise ValueError("the study view needs every fixed mode on easy, medium and hard")
    fig = figures(dict(scores), targets)
    return {"means": fig.means, "ratios": fig.ratios,
            "orderings": [(name, value) for name, value, _ in fig.orderings],
            "adaptive": paired_comparison(metrics) if any(
                m.mode == "adaptive" for m in metrics) else []}


def _study_lines(label: str, view: dict) -> list[str]:
    means = " / ".join(f"{v:.1f}" for v in view["means"].values())
    ratios = " ".join(f"{k} {v:.2f}" for k, v in view["ratios"].items())
    order = "; ".join(f"{name.replace(' (margin)', '')} {value:+.1f}" if "margin" in name
                      else f"{name} {value:.2f}" for name, value in view["orderings"])
    lines = [f"{label}: means {means}; {ratios}", f"  orderings: {order}"]
    for r in view["adaptive"]:
        ci = (f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}]" if r["ci_low"] is not None
              else "[-]")
        lines.append(f"  adaptive - {r['best_fixed']} on {r['layout']}: "
                     f"{r['diff_mean']:+.1f} {ci} (n {r['pairs']})")
    return lines


def _table(rows: list[dict], columns: tuple[str, ...], title: str) -> str:
    head = ["layout", "mode", *(SHORT.get(c, c) for c in columns)]
    lines = [title, "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        cells = [str(r["layout"]), str(r["mode"]), *(
            f"{r[c]:.1f}" if isinstance(r.get(c), float) else "-" for c in columns)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("db", nargs="+", help="an hrtml eval store (--db); with --study, several")
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument("--study", action="store_true",
                    help="the targets' view (means, ratios, orderings, adaptive - best)")
    args = ap.parse_args()
    for db in args.db:
        if not Path(db).is_file():
            print(f"error: no store at {db}", file=sys.stderr)
            raise SystemExit(2)
    if args.study:
        _print_study(args.db)
        return
    if len(args.db) > 1:
        print("error: one store at a time (several only with --study)", file=sys.stderr)
        raise SystemExit(2)
    args.db = args.db[0]
    try:
        rows = effects(args.db)
    except sqlite3.DatabaseError as error:
        print(f"error: {args.db} is not an hrtml store ({error})", file=sys.stderr)
        raise SystemExit(2) from None
    print(_table(rows, ("score", *TIME, "blocking_robot", "blocked_by_robot",
                                 "robot_still"),
                 "Seconds per trial (robot_still: share of ticks)"))
    print()
    print(_table(rows, ADVICE, "Advice per trial"))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


def _print_study(dbs: list[str]) -> None:
    pooled: list[TrialMetrics] = []
    try:
        for db in dbs:
            metrics = trial_metrics(db)
            pooled += metrics
            print("\n".join(_study_lines(db, study(metrics))))
        if len(dbs) > 1:
            print("\n".join(_study_lines("pooled", study(pooled))))
    except (sqlite3.DatabaseError, StoreError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
