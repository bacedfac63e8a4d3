"""An evaluation's figures, recomputed from the store alone: per trial, then per group.

`trial_metrics` reads each trial's figures (`hrtml_core.store.queries`) and
adds where an adaptive mode spent its ticks; `summarize` gives the means
and SDs per layout, mode and human model that `hrtml eval` prints and
`hrtml report` writes.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from hrtml_core.evaluation.plan import DEFAULT_LAYOUTS, MODE_ORDER
from hrtml_core.store.queries import TrialCounts, TrialFigures, trial_figures

READING_TICKS = "reading_ticks"
"""`trial_metrics` name: ticks the simulated human lost reading the robot's messages."""
INITIAL_MODE = "initial_mode"
"""`trial_metrics` name: an adaptive mode's sub-mode before its first switch."""


@dataclass
class TrialMetrics(TrialCounts):
    """One trial's figures, all recomputed from the store (the rows of trials.csv)."""

    reading_ticks: float | None
    """None where nothing reported it (people, or a human model without reading time)."""
    simulated: bool = True
    mode_share: dict[str, float] = field(default_factory=dict)
    """Share of the trial's ticks spent in each (sub-)mode; a fixed mode is all itself."""
    timeline: list[tuple[int, int, str]] = field(default_factory=list)
    """(start tick, end tick, mode) segments, from `mode_switches`."""
    switches: int = 0
    tick_seconds: float | None = None

    def csv_row(self) -> dict[str, Any]:
        row = asdict(self)
        return {name: row[name] for name in CSV_COLUMNS}


CSV_COLUMNS: tuple[str, ...] = ("id", "layout", "mode", "human", "participant", "seed", "score",
                                "soups", "robot_messages", "human_messages", "fallbacks",
                                "reading_ticks")


def _timeline(ticks: int, mode: str, initial: str | None,
              switches: list[tuple[int, str, str]]) -> list[tuple[int, int, str]]:
    if not switches:
        return [(0, ticks, initial or mode)] if ticks else []
    segments: list[tuple[int, int, str]] = []
    start, current = 0, initial or switches[0][1]
    for tick, _from, to in switches:
        if tick > start:
            segments.append((start, tick, current))
        start, current = tick, to
    if ticks > start:
        segments.append((start, ticks, current))
    return segments


def from_figures(f: TrialFigures) -> TrialMetrics:
    """A trial's metrics from what the store read back."""
    reading = f.metrics.get(READING_TICKS)
    initial = f.metrics.get(INITIAL_MODE)
    segments = _timeline(f.ticks, f.mode, initial if isinstance(initial, str) else None,
                         f.switches)
    share: dict[str, float] = {}
    for start, end, mode in segments:
        share[mode] = share.get(mode, 0.0) + (end - start) / f.ticks
    counts = {c.name: getattr(f, c.name) for c in fields(TrialCounts)}
    return TrialMetrics(
        **counts, reading_ticks=reading if isinstance(reading, int | float) else None,
        simulated=f.simulated, mode_share={m: round(v, 4) for m, v in share.items()},
        timeline=segments, switches=len(f.switches), tick_seconds=f.extra.get("tick_seconds"))


def trial_metrics(db: str | Path, trial_ids: Sequence[int] | None = None,
                  status: str | None = "finished",
                  simulated: frozenset[str] | None = None) -> list[TrialMetrics]:
    """Per-trial figures for the given trials (None: every trial with `status`), in id order.

    Reading time and an adaptive mode's first sub-mode are the trial's
    `trial_metrics` rows (`READING_TICKS`, `INITIAL_MODE`); the rest comes
    from the trial and its records (see `store.queries.trial_figures`, which
    also says when a trial counts as simulated).
    """
    return [from_figures(f) for f in trial_figures(db, trial_ids, status, simulated)]


def mode_rank(mode: str) -> tuple[int, str]:
    """Sort key: HRT-ML's order first, then any other mode by name."""
    return (MODE_ORDER.index(mode), "") if mode in MODE_ORDER else (len(MODE_ORDER), mode)


def layout_rank(layout: str) -> tuple[int, str]:
    order = ("tutorial",) + DEFAULT_LAYOUTS
    return (order.index(layout), "") if layout in order else (len(order), layout)


def _mean(values: Sequence[float]) -> float | None:
    return round(statistics.fmean(values), 3) if values else None


def _sd(values: Sequence[float]) -> float | None:
    return round(statistics.stdev(values), 3) if len(values) > 1 else (0.0 if values else None)


def summarize(metrics: Sequence[TrialMetrics]) -> list[dict[str, Any]]:
    """One row per (layout, mode, human): means and SDs, in layout then mode order."""
    groups: dict[tuple[str, str, str], list[TrialMetrics]] = {}
    for m in metrics:
        groups.setdefault((m.layout, m.mode, m.human), []).append(m)
    rows = []
    for (layout, mode, human), group in sorted(
            groups.items(), key=lambda kv: (layout_rank(kv[0][0]), mode_rank(kv[0][1]),
                                            kv[0][2])):
        scores = [float(m.score) for m in group]
        reading = [m.reading_ticks for m in group if m.reading_ticks is not None]
        share: dict[str, float] = {}
        for m in group:
            for sub, value in m.mode_share.items():
                share[sub] = share.get(sub, 0.0) + value / len(group)
        rows.append({
            "layout": layout, "mode": mode, "human": human, "trials": len(group),
            "score_mean": _mean(scores), "score_sd": _sd(scores),
            "soups_mean": _mean([float(m.soups) for m in group]),
            "robot_messages_mean": _mean([float(m.robot_messages) for m in group]),
            "reading_ticks_mean": _mean(reading),
            "fallbacks_mean": _mean([float(m.fallbacks) for m in group]),
            "mode_share": {k: round(v, 3) for k, v in sorted(share.items(),
                                                             key=lambda kv: mode_rank(kv[0]))},
        })
    return rows


FIXED_MODES: tuple[str, ...] = MODE_ORDER[:4]
"""HRT-ML's four fixed agents, against which an adaptive mode is compared."""

_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)
"""Student's t, 97.5 % quantile, for 1..30 degrees of freedom (then about 1.96-2.04)."""


def t975(df: int) -> float:
    if df < 1:
        return math.nan
    if df <= len(_T975):
        return _T975[df - 1]
    return 1.96 + 2.4 / df  # within 0.002 of the exact quantile beyond 30


def paired_comparison(metrics: Sequence[TrialMetrics], mode: str = "adaptive",
                      against: Sequence[str] = FIXED_MODES) -> list[dict[str, Any]]:
    """Per layout (and human model): `mode` minus the best of `against` (by mean score),
    participant by participant, with the mean difference and its 95 % t interval.

    Only participants who played both are paired; the best fixed mode is chosen on
    the same trials, so the interval is optimistic for it by the choice of the best.
    """
    scores: dict[tuple[str, str, str], dict[str, float]] = {}
    for m in metrics:
        scores.setdefault((m.layout, m.human, m.mode), {})[m.participant or str(m.id)] = \
            float(m.score)
    rows = []
    for layout, human in sorted({(k[0], k[1]) for k in scores},
                                key=lambda lh: (layout_rank(lh[0]), lh[1])):
        mine = scores.get((layout, human, mode))
        fixed = {f: scores[(layout, human, f)] for f in against if (layout, human, f) in scores}
        if not mine or not fixed:
            continue
        best = max(fixed, key=lambda f: (statistics.fmean(fixed[f].values()),
                                         -against.index(f)))
        people = sorted(set(mine) & set(fixed[best]))
        diffs = [mine[p] - fixed[best][p] for p in people]
        if not diffs:
            continue
        mean = statistics.fmean(diffs)
        half = t975(len(diffs) - 1) * statistics.stdev(diffs) / math.sqrt(len(diffs)) \
            if len(diffs) > 1 else math.nan
        rows.append({"layout": layout, "human": human, "mode": mode, "best_fixed": best,
                     "pairs": len(diffs), "mode_mean": round(statistics.fmean(
                         mine[p] for p in people), 3),
                     "best_mean": round(statistics.fmean(fixed[best][p] for p in people), 3),
                     "diff_mean": round(mean, 3),
                     "ci_low": round(mean - half, 3) if math.isfinite(half) else None,
                     "ci_high": round(mean + half, 3) if math.isfinite(half) else None})
    return rows
