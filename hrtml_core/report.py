"""`hrtml report`: plots and a CSV from any store, simulated or from people.

Everything is recomputed from the store (`evaluation.metrics.trial_metrics`), so a
report of an evaluation and a report of a study are made the same way. The
score figure is the paper's: one panel per layout, one box per feedback mode
in the fixed order inactive, passive, active, superactive, adaptive, with
the paper's colours (IFA blue, PFA red, AFA green, SFA yellow) and purple
for adaptive. matplotlib is an optional extra, imported only here.
"""

from __future__ import annotations

import csv
import math
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.evaluation.metrics import (
    CSV_COLUMNS,
    TrialMetrics,
    layout_rank,
    mode_rank,
    summarize,
    trial_metrics,
)
from hrtml_core.store.queries import check_store, damaged

MODE_COLOURS: dict[str, str] = {
    "inactive": "#1f77b4",     # blue, IFA in the paper's figure
    "passive": "#d62728",      # red, PFA
    "active": "#2ca02c",       # green, AFA
    "superactive": "#e6b422",  # yellow, SFA
    "adaptive": "#9467bd",     # purple, ours
}
OTHER_COLOUR = "#7f7f7f"
PAPER_NAMES = {"inactive": "IFA", "passive": "PFA", "active": "AFA", "superactive": "SFA"}
TIMELINE_TRIALS = 8
"""How many trials the adaptive timeline shows."""


class ReportError(HrtmlError):
    """A report that cannot be made (no store, no trials, no matplotlib)."""


@dataclass
class Report:
    """What `write_report` wrote, and what it left out and why."""

    out: Path
    files: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    source: str = ""
    trials: int = 0
    study: list[str] = field(default_factory=list)
    """README lines of the study figures (preferences, ratings, their relation)."""
    timeline: str = ""
    """Which trials the adaptive timeline shows and how they were chosen."""


def colour(mode: str) -> str:
    return MODE_COLOURS.get(mode, OTHER_COLOUR)


def fmt(value: float | None, digits: int = 1) -> str:
    """A table cell: a rounded number, or a dash for no data (README.txt, `hrtml eval`)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}f}"


def describe_source(metrics: Sequence[TrialMetrics]) -> str:
    """Whether the trials are simulated (naming the human models) or from people."""
    sim = sorted({m.human for m in metrics if m.simulated})
    people = sorted({m.human for m in metrics if not m.simulated})
    n_sim = sum(1 for m in metrics if m.simulated)
    if sim and not people:
        return f"simulated humans (models: {', '.join(sim)})"
    if people and not sim:
        return f"people (human: {', '.join(people)})"
    return (f"mixed: {n_sim} trials with simulated humans ({', '.join(sim)}), "
            f"{len(metrics) - n_sim} with people ({', '.join(people)})")


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError:
        raise ReportError("hrtml report needs matplotlib: pip install 'hrtml[report]'") from None
    matplotlib.use("Agg", force=True)  # files only, never a window
    import matplotlib.pyplot as plt

    return plt


def _by_layout(metrics: Sequence[TrialMetrics]) -> dict[str, list[TrialMetrics]]:
    layouts: dict[str, list[TrialMetrics]] = {}
    for m in sorted(metrics, key=lambda m: layout_rank(m.layout)):
        layouts.setdefault(m.layout, []).append(m)
    return layouts


def _modes(metrics: Sequence[TrialMetrics]) -> list[str]:
    return sorted({m.mode for m in metrics}, key=mode_rank)


def _label(mode: str) -> str:
    return f"{mode}\n({PAPER_NAMES[mode]})" if mode in PAPER_NAMES else mode


def no_data(ax: Any) -> None:
    """A panel with nothing to draw says so, instead of showing an empty axis."""
    ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center",
            fontsize=11, color="#777777")
    ax.set_yticks([])


def _box_figure(plt: Any, metrics: Sequence[TrialMetrics], value: Any, ylabel: str,
                title: str, subtitle: str, path: Path) -> None:
    """One panel per layout, one box per mode (fixed order and colours), trials as dots."""
    layouts = _by_layout(metrics)
    modes = _modes(metrics)
    fig, axes = plt.subplots(1, len(layouts), figsize=(3.6 * len(layouts) + 0.8, 4.2),
                             squeeze=False)
    for ax, (layout, rows) in zip(axes[0], layouts.items(), strict=True):
        data = [[float(value(m)) for m in rows if m.mode == mode and value(m) is not None]
                for mode in modes]
        positions = [i + 1 for i, d in enumerate(data) if d]
        shown = [d for d in data if d]
        if shown:
            boxes = ax.boxplot(shown, positions=positions, widths=0.6, patch_artist=True,
                               showfliers=False)
            for patch, i in zip(boxes["boxes"], positions, strict=True):
                patch.set_facecolor(colour(modes[i - 1]))
                patch.set_alpha(0.75)
            for median in boxes["medians"]:
                median.set_color("black")
            for i, d in zip(positions, shown, strict=True):
                # Deterministic jitter so the dots of equal values stay visible.
                xs = [i + ((k % 7) - 3) * 0.05 for k in range(len(d))]
                ax.scatter(xs, d, s=9, color="black", alpha=0.5, zorder=3)
        else:
            no_data(ax)
        values = [v for d in shown for v in d]
        if values and all(v >= 0 for v in values):
            # counts and scores: the zero line keeps sizes honest (all zero: still a scale)
            ax.set_ylim(bottom=0, top=None if max(values) > 0 else 1)
        ax.set_xticks(range(1, len(modes) + 1), [_label(m) for m in modes], fontsize=8)
        ax.set_title(layout)
        ax.set_ylabel(ylabel)  # every panel: they are read one at a time
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{title}\n{subtitle}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _timeline_figure(plt: Any, metrics: Sequence[TrialMetrics], subtitle: str,
                     path: Path) -> str:
    """Sub-mode over time for a few trials that switched mode; returns the caption that
    says which trials these are and how they were chosen ("" when none switched)."""
    # An adaptive trial records its start as a switch too (adaptive -> its first level):
    # a trial switched only when its timeline has more than one segment.
    recorded = [m for m in metrics if m.switches > 0]
    switched = [m for m in recorded if len(m.timeline) > 1]
    pool = switched or recorded
    # The trials that changed mode most first, a few from each layout.
    pool.sort(key=lambda m: (-len(m.timeline), m.mode != "adaptive", m.id))
    per_layout = max(1, TIMELINE_TRIALS // max(1, len({m.layout for m in pool})))
    chosen: list[TrialMetrics] = []
    for layout in sorted({m.layout for m in pool}, key=layout_rank):
        chosen += [m for m in pool if m.layout == layout][:per_layout]
    chosen = chosen[:TIMELINE_TRIALS]
    if not chosen:
        return ""
    if switched:
        caption = (f"{len(chosen)} of the {len(switched)} trials that switched mode: those "
                   f"that switched most, up to {per_layout} per layout")
    else:
        caption = (f"{len(chosen)} of the {len(recorded)} adaptive trials (none switched "
                   f"after its start), up to {per_layout} per layout")
    fig, ax = plt.subplots(figsize=(10, 0.55 * len(chosen) + 2.2))
    seconds = all(m.tick_seconds for m in chosen)
    seen: dict[str, Any] = {}
    for row, m in enumerate(chosen):
        scale = float(m.tick_seconds or 1.0) if seconds else 1.0
        for start, end, mode in m.timeline:
            bar = ax.barh(row, (end - start) * scale, left=start * scale, height=0.7,
                          color=colour(mode))
            seen.setdefault(mode, bar)
    ax.set_yticks(range(len(chosen)),
                  [f"#{m.id} {m.layout} {m.participant or ''}".strip() for m in chosen],
                  fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("seconds of game time" if seconds else "tick")
    ax.legend([seen[k] for k in sorted(seen, key=mode_rank)], sorted(seen, key=mode_rank),
              loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    ax.set_ylabel("trial")
    fig.suptitle(f"Mode in force over each trial (from mode_switches)\n{caption}\n{subtitle}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return caption


_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(value: object) -> object:
    """A value for trials.csv: text a spreadsheet would run as a formula (a layout
    named "=1+2+cmd|x") gets a leading apostrophe; numbers stay numbers."""
    if value is None:
        return ""
    if isinstance(value, str) and value.startswith(_FORMULA_START):
        return "'" + value
    return value


def write_csv(metrics: Sequence[TrialMetrics], path: Path) -> None:
    """trials.csv: one row per trial; an empty cell where a figure was not recorded."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(CSV_COLUMNS))
        writer.writeheader()
        for m in metrics:
            writer.writerow({k: csv_cell(v) for k, v in m.csv_row().items()})


def write_report(db: str | Path, out: str | Path | None = None, *,
                 simulated: frozenset[str] | None = None) -> Report:
    """Read the store's finished trials, write the plots, trials.csv and README.txt.

    The store is only read; a file SQLite cannot read is one StoreError.
    """
    path = check_store(db)
    try:
        return _write_report(path, out, simulated)
    except sqlite3.DatabaseError as error:
        raise damaged(path, error) from None


def _write_report(path: str, out: str | Path | None, simulated: frozenset[str] | None
                  ) -> Report:
    metrics = trial_metrics(path, simulated=simulated)
    if not metrics:
        raise ReportError(f"{path} has no finished trials to report")
    plt = _pyplot()
    out_dir = Path(out) if out is not None else Path(path).parent / (Path(path).stem + "-report")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ReportError(f"cannot write the report to {out_dir}: {error}") from None
    source = describe_source(metrics)
    subtitle = f"{len(metrics)} trials, {source}"
    report = Report(out=out_dir, source=source, trials=len(metrics))

    def target(name: str) -> Path:
        file = out_dir / name
        report.files.append(file)
        return file

    from hrtml_core.report_study import split_sources, write_study_figures

    for suffix, who, group in split_sources(metrics):  # people and simulations never share
        sub = f"{len(group)} trials, {describe_source(group)}"
        _box_figure(plt, group, lambda m: m.score, "score",
                    f"Score per layout by feedback mode ({who})", sub,
                    target(f"scores{suffix}.png"))
        _box_figure(plt, group, lambda m: m.robot_messages, "robot messages per trial",
                    f"Robot messages by feedback mode ({who})", sub,
                    target(f"messages{suffix}.png"))
    if any(m.reading_ticks is not None for m in metrics):
        _box_figure(plt, metrics, lambda m: m.reading_ticks, "ticks lost reading",
                    "Human reading time by feedback mode", subtitle, target("reading_time.png"))
    else:
        report.notes.append("no reading time recorded (only simulated humans report it): "
                            "reading_time.png not written")
    timeline = out_dir / "adaptive_timeline.png"
    report.timeline = _timeline_figure(plt, metrics, subtitle, timeline)
    if report.timeline:
        report.files.append(timeline)
    else:
        report.notes.append("no trial switched feedback mode (mode_switches is empty): "
                            "adaptive_timeline.png not written")
    report.study = write_study_figures(plt, path, metrics, target, report.notes, colour,
                                       mode_rank, layout_rank)
    write_csv(metrics, target("trials.csv"))
    readme = target("README.txt")
    readme.write_text(_readme(path, metrics, report), encoding="utf-8")
    return report


def _readme(db: str, metrics: Sequence[TrialMetrics], report: Report) -> str:
    if all(m.simulated for m in metrics):
        kind = ("These are SIMULATIONS: the human partner is a model, not a person. They "
                "show how the robot's feedback modes play with that model, not how people "
                "fare.")
    elif not any(m.simulated for m in metrics):
        kind = "These trials were played by people."
    else:
        kind = "Simulated and human trials are mixed here: read the 'human' column."
    lines = [f"hrtml report of {db}", "", f"Trials: {len(metrics)} finished, {report.source}.",
             kind, "", "Files:"]
    about = {
        "scores.png": "score per trial, one panel per layout, one box per feedback mode",
        "messages.png": "robot messages per trial by mode",
        "reading_time.png": "ticks the simulated human lost reading the robot, by mode",
        "adaptive_timeline.png": f"the mode in force over time in {report.timeline}",
        "trials.csv": "one row per trial: " + ", ".join(CSV_COLUMNS),
        "README.txt": "this file",
    }
    study_files = {line.split(":", 1)[0] for line in report.study}
    lines += [f"  {f.name}: "
              f"{about.get(f.name.replace('_people', '').replace('_simulated', ''), '')}"
              for f in report.files if f.name not in study_files]
    lines += [f"  {line}" for line in report.study]
    if report.notes:
        lines += ["", "Notes:"] + [f"  {n}" for n in report.notes]
    heading = ("Means per layout and mode (score ± SD, soups, robot messages, reading ticks, "
               "fallbacks):")
    lines += ["", heading]
    for row in summarize(metrics):
        lines.append(f"  {row['layout']:<10} {row['mode']:<12} {row['human']:<9} "
                     f"n={row['trials']:<3} score {fmt(row['score_mean'])} ± "
                     f"{fmt(row['score_sd'])}  soups {fmt(row['soups_mean'], 2)}  "
                     f"messages {fmt(row['robot_messages_mean'])}  reading "
                     f"{fmt(row['reading_ticks_mean'])}  fallbacks "
                     f"{fmt(row['fallbacks_mean'], 2)}")
    return "\n".join(lines) + "\n"
