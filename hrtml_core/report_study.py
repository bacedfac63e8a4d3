"""Study figures for `hrtml report`: what people said, beside what they scored.

From the survey answers in a store: the preferred agent per layout (bars),
the 1-7 ratings (satisfaction, engagement, trust, perceived intelligence) by
mode and layout with standard-error bars, and the satisfaction-engagement
relation (Pearson r and its two-sided p). People's and simulated trials are
never drawn in one panel: `split_sources` gives each its own figure, and
every title says which it is. Reads the store through its public API only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hrtml_core.report import no_data

RATINGS: tuple[str, ...] = ("satisfaction", "engagement", "trust", "intelligence")
PREFERRED = "preferred:"


def split_sources(metrics: Sequence[Any]) -> list[tuple[str, str, list[Any]]]:
    """(file suffix, who, trials) per source: one group, or people and simulations apart."""
    people = [m for m in metrics if not m.simulated]
    sim = [m for m in metrics if m.simulated]
    if people and sim:
        return [("_people", "people", people), ("_simulated", "simulated humans", sim)]
    return [("", "people" if people else "simulated humans", list(metrics))]


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny, c, d = 1e-300, 1.0, 1.0 - (a + b) * x / (a + 1)
    d = 1 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1 + num * d
            d = 1 / (d if abs(d) > tiny else tiny)
            c = 1 + num / c if abs(1 + num / c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1) < 1e-12:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    if x <= 0:
        return 0.0
    if x >= 1:
        return 1.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                     + a * math.log(x) + b * math.log(1 - x))
    if x < (a + 1) / (a + b + 2):
        return front * _betacf(a, b, x) / a
    return 1 - front * _betacf(b, a, 1 - x) / b


def pearson(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float] | None:
    """Pearson's r and the two-sided p of t = r sqrt((n-2)/(1-r^2)); None if undefined."""
    n = len(xs)
    if n < 3:
        return None
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    syy = sum((y - my) ** 2 for y in ys)
    if sxx == 0 or syy == 0:
        return None
    r = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / math.sqrt(sxx * syy)
    r = max(-1.0, min(1.0, r))
    if abs(r) == 1:
        return r, 0.0
    df = n - 2
    t2 = r * r * df / (1 - r * r)
    return r, _betainc(df / 2, 0.5, df / (df + t2))


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, 0.0
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, sd / math.sqrt(n)


def read_answers(db: str) -> tuple[dict[tuple[int, str], float], list[tuple[str, str, str]]]:
    """Ratings by (trial id, question) and preferences as (participant, layout, mode)."""
    from hrtml_core.store import Store

    ratings: dict[tuple[int, str], float] = {}
    preferred: dict[tuple[str, str], str] = {}
    with Store(db, readonly=True) as store:  # a report never writes
        for a in store.survey_answers():
            if a.trial_id is not None and a.question_id in RATINGS and \
                    isinstance(a.answer, int | float):
                ratings[(a.trial_id, a.question_id)] = float(a.answer)  # the latest wins
            elif a.trial_id is None and a.question_id.startswith(PREFERRED) and \
                    isinstance(a.answer, str):
                preferred[(a.participant, a.question_id[len(PREFERRED):])] = a.answer
    return ratings, [(p, lay, mode) for (p, lay), mode in preferred.items()]


def write_study_figures(plt: Any, db: str, metrics: Sequence[Any], target: Callable[[str], Path],
                        notes: list[str], colour: Callable[[str], str],
                        modes_order: Callable[[str], Any], layouts_order: Callable[[str], Any]
                        ) -> list[str]:
    """Preferences, ratings and the satisfaction-engagement relation; README lines back."""
    ratings, preferred = read_answers(db)
    lines: list[str] = []
    if preferred:
        _preferred_figure(plt, preferred, target("preferred.png"), colour, modes_order,
                          layouts_order)
        lines.append(f"preferred.png: preferred agent per layout ({len({p for p, _, _ in preferred})}"
                     " people)")
    for suffix, who, group in split_sources(metrics):
        rated = [m for m in group if any((m.id, q) in ratings for q in RATINGS)]
        if not rated:
            continue
        _ratings_figure(plt, rated, ratings, who, target(f"ratings{suffix}.png"), colour,
                        modes_order, layouts_order)
        lines.append(f"ratings{suffix}.png: ratings (1-7) by mode and layout, mean ± SE, {who}")
        pairs = [(ratings[(m.id, "satisfaction")], ratings[(m.id, "engagement")])
                 for m in rated if (m.id, "satisfaction") in ratings
                 and (m.id, "engagement") in ratings]
        stat = pearson([p[0] for p in pairs], [p[1] for p in pairs])
        _relation_figure(plt, pairs, stat, who, target(f"satisfaction_engagement{suffix}.png"))
        text = "undefined (fewer than 3 trials or no spread)" if stat is None else \
            f"r = {stat[0]:.3f}, p = {stat[1]:.3g}"
        lines.append(f"satisfaction_engagement{suffix}.png: {who}, n = {len(pairs)}, {text}")
    if not lines:
        notes.append("no survey answers (ratings or preferences): no study figures written")
    return lines


def _preferred_figure(plt: Any, preferred: list[tuple[str, str, str]], path: Path,
                      colour: Callable[[str], str], modes_order: Any, layouts_order: Any
                      ) -> None:
    layouts = sorted({lay for _, lay, _ in preferred}, key=layouts_order)
    modes = sorted({m for _, _, m in preferred}, key=modes_order)
    fig, ax = plt.subplots(figsize=(2.2 * len(layouts) + 2.5, 3.8))
    width = 0.8 / len(modes)
    for k, mode in enumerate(modes):
        counts = [sum(1 for _, lay, m in preferred if lay == layout and m == mode)
                  for layout in layouts]
        ax.bar([i + (k - (len(modes) - 1) / 2) * width for i in range(len(layouts))], counts,
               width, label=mode, color=colour(mode))
    ax.set_xticks(range(len(layouts)), layouts)
    ax.set_ylabel("participants preferring it")
    ax.legend(fontsize=8, frameon=False)
    fig.suptitle("Preferred agent per layout (people's answers)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _ratings_figure(plt: Any, rated: list[Any], ratings: dict[tuple[int, str], float],
                    who: str, path: Path, colour: Callable[[str], str], modes_order: Any,
                    layouts_order: Any) -> None:
    layouts = sorted({m.layout for m in rated}, key=layouts_order)
    modes = sorted({m.mode for m in rated}, key=modes_order)
    fig, axes = plt.subplots(1, len(RATINGS), figsize=(3.4 * len(RATINGS), 3.8), squeeze=False)
    width = 0.8 / len(modes)
    for ax, question in zip(axes[0], RATINGS, strict=True):
        drawn = False
        for k, mode in enumerate(modes):
            xs, means, errors = [], [], []
            for i, layout in enumerate(layouts):
                values = [ratings[(m.id, question)] for m in rated if m.mode == mode
                          and m.layout == layout and (m.id, question) in ratings]
                if values:
                    mean, se = mean_se(values)
                    xs.append(i + (k - (len(modes) - 1) / 2) * width)
                    means.append(mean)
                    errors.append(se)
            ax.bar(xs, means, width, yerr=errors, capsize=3, color=colour(mode), label=mode)
            drawn = drawn or bool(xs)
        ax.set_xticks(range(len(layouts)), layouts)
        ax.set_ylim(0, 7.5)
        ax.set_title(question)
        ax.set_ylabel("rating (1-7), mean ± SE")  # every panel: they are read one at a time
        ax.grid(axis="y", alpha=0.3)
        if not drawn:
            no_data(ax)
    axes[0][-1].legend(fontsize=7, frameon=False, loc="upper right")
    fig.suptitle(f"Ratings by feedback mode and layout: {len(rated)} trials, {who}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _relation_figure(plt: Any, pairs: list[tuple[float, float]],
                     stat: tuple[float, float] | None, who: str, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    xs = [x + ((k % 5) - 2) * 0.04 for k, (x, _) in enumerate(pairs)]
    ax.scatter(xs, [y for _, y in pairs], s=18, alpha=0.6, color="#333")
    ax.set_xlabel("satisfaction")
    ax.set_ylabel("engagement")
    ax.set_xlim(0.5, 7.5)
    ax.set_ylim(0.5, 7.5)
    text = "r undefined" if stat is None else f"r = {stat[0]:.2f}, p = {stat[1]:.3g}"
    fig.suptitle(f"Satisfaction vs engagement ({who}, n = {len(pairs)})\n{text}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
