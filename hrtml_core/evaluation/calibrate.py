"""Fitting a simulated population to HRT-ML's published figures (`hrtml calibrate`).

The targets are data (`hrtml_study.toml`, each figure with its paper section):
the layout means over the four agents, and the orderings of the agents the text
states. `simulate` plays the study's design (layouts x the four agents x the
participants, 60-s trials) with a population; `figures` computes the same
figures from the scores; `loss` scores the distance; `fit` moves the
population's distribution parameters (the knobs) by a bounded coordinate
search, on one seed. The fit sees only the scores per mode: the human model it
tunes never learns which mode is running (a person meets every mode with the
same parameters), so what differs between modes is the robot's doing.

Besides the scores, the study's partners are fitted to how people moved in the
authors' game logs (`[[behaviour]]` in the toml: the share of 0.5-s steps on which
they stood still, per layout). A human model reports it through a `behaviour`
attribute with `figures()` (the `sim` model's `plugins/humans/behaviour.py`);
a model without one is fitted to the scores alone.
"""

from __future__ import annotations

import math
import multiprocessing
import statistics
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from typing import Any

from hrtml_core.evaluation.crn import seeded_backend
from hrtml_core.evaluation.plan import Participant, TrialSpec, derive_seed, plan_trials
from hrtml_core.evaluation.population import PopulationSpec
from hrtml_core.evaluation.run import MP_CONTEXT, build_human
from hrtml_core.plugins import HrtmlPluginManager

AGENTS: tuple[str, ...] = ("inactive", "passive", "active", "superactive")
STUDY_LLM = "degraded:rules"
"""The study's condition: a robot whose reasoning is slowed and degraded (see docs)."""

Scores = dict[tuple[str, str], list[float]]
Played = tuple[float, float]
"""One trial's score and the human's still share (NaN when the model does not report it)."""


@dataclass(frozen=True)
class Targets:
    """The study's figures: layout means, orderings, and the design they come from."""

    means: dict[str, float]
    orderings: list[dict[str, Any]]
    sections: dict[str, str]
    design: dict[str, Any]
    still: dict[str, float] = field(default_factory=dict)
    """Share of the game's 0.5-s steps on which people stood still, per layout."""

    @property
    def layouts(self) -> list[str]:
        return list(self.means)

    def ratios(self) -> dict[str, float]:
        first = self.layouts[0]
        return {f"{lay}/{first}": self.means[lay] / self.means[first]
                for lay in self.layouts[1:]}


def load_targets() -> Targets:
    """The published figures shipped with hrtml (`hrtml_core/evaluation/hrtml_study.toml`)."""
    text = resources.files("hrtml_core.evaluation").joinpath("hrtml_study.toml").read_text(
        encoding="utf-8")
    data = tomllib.loads(text)
    means = {m["layout"]: float(m["score"]) for m in data["mean"]}
    sections = {f"mean {m['layout']}": m["section"] for m in data["mean"]}
    sections.update({f"order {o['layout']}": o["section"] for o in data["ordering"]})
    behaviour = data.get("behaviour", [])
    sections.update({f"still {b['layout']}": b["source"] for b in behaviour})
    return Targets(means=means, orderings=list(data["ordering"]), sections=sections,
                   design=dict(data["design"]),
                   still={b["layout"]: float(b["still_share"]) for b in behaviour})


# ------------------------------------------------------------- simulating --

_pm: HrtmlPluginManager | None = None


def _init(load_entry_points: bool) -> None:
    global _pm
    from hrtml_core.plugins import get_plugin_manager

    _pm = get_plugin_manager(load_entry_points=load_entry_points)


def play(spec: TrialSpec, pm: HrtmlPluginManager) -> Played:
    """One trial without a store, as `hrtml eval` plays it; its score and still share.

    Not `run.run_trial`: that returns the score only, and the fit also needs what the
    human's hands did, which only the human model knows.
    """
    from hrtml_core.framework.session import Session, SessionConfig
    from hrtml_core.kitchen.layout_files import load_layout

    layout = load_layout(spec.source or spec.layout)
    human = build_human(spec, layout, pm)
    summary = Session(SessionConfig(
        layout=spec.source or spec.layout, mode=spec.mode, backend=spec.backend,
        planner=spec.planner, human=spec.human, participant=spec.participant,
        seed=spec.seed, seconds=spec.seconds), human, pm=pm, layout=layout).run()
    behaviour = getattr(human, "behaviour", None)
    still = behaviour.figures()["still_share"] if behaviour is not None else math.nan
    return float(summary.score), still


def _play(spec: TrialSpec) -> Played:
    assert _pm is not None
    return play(spec, _pm)


def simulate(population: PopulationSpec, *, pm: HrtmlPluginManager, seed: int,
             participants: int, llm: str = STUDY_LLM,
             layouts: Sequence[str] = ("easy", "medium", "hard"),
             modes: Sequence[str] = AGENTS, seconds: float | None = None,
             workers: int = 1, still: Scores | None = None) -> Scores:
    """Scores per (layout, mode), one per participant in participant order (no store).

    `still`, when given, is filled the same way with the human's still shares.
    """
    people = [Participant(id=m.id, model=m.model, params=m.params,
                          seed=derive_seed(seed, m.id))
              for m in population.sample(participants, seed, prefix=f"cal{seed}")]
    plan = [replace(spec, backend=seeded_backend(spec.backend, spec.seed)) for spec in
            plan_trials(list(layouts), list(modes), people, seed=seed, seconds=seconds,
                        backend=llm)]
    if workers > 1:
        ctx = multiprocessing.get_context(MP_CONTEXT)
        with ctx.Pool(workers, initializer=_init, initargs=(pm.entry_points_loaded,)) as pool:
            results = pool.map(_play, plan, chunksize=4)
    else:
        results = [play(spec, pm) for spec in plan]
    by_person = {p.id: i for i, p in enumerate(people)}
    scores: Scores = {}
    for spec, (score, still_share) in zip(plan, results, strict=True):
        row = scores.setdefault((spec.layout, spec.mode), [0.0] * len(people))
        row[by_person[spec.participant]] = score
        if still is not None:
            still.setdefault((spec.layout, spec.mode), [math.nan] * len(people))[
                by_person[spec.participant]] = still_share
    return scores


# --------------------------------------------------------------- figures ---

def mode_means(scores: Scores) -> dict[tuple[str, str], float]:
    return {k: statistics.fmean(v) for k, v in scores.items()}


def _margin(means: dict[tuple[str, str], float], lay: str, o: dict[str, Any]
            ) -> list[tuple[str, float, float]]:
    """(name, simulated value, target) per ordering statement; a margin > 0 holds."""
    out = []
    if "best" in o:
        others = [means[(lay, m)] for m in AGENTS if m != o["best"]]
        out.append((f"{lay}: {o['best']} best (margin)", means[(lay, o["best"])] - max(others),
                    0.0))
    if "lowest" in o:
        others = [means[(lay, m)] for m in AGENTS if m != o["lowest"]]
        out.append((f"{lay}: {o['lowest']} lowest (margin)",
                    min(others) - means[(lay, o["lowest"])], 0.0))
    for hi, lo in o.get("above", []):
        out.append((f"{lay}: {hi} > {lo} (margin)", means[(lay, hi)] - means[(lay, lo)], 0.0))
    if "ratio" in o:
        hi, lo = o["ratio"]
        ratio = means[(lay, hi)] / means[(lay, lo)] if means[(lay, lo)] > 0 else math.inf
        out.append((f"{lay}: {hi} / {lo}", ratio, float(o["value"])))
    return out


@dataclass
class Figures:
    """The simulated counterparts of the targets."""

    means: dict[str, float]
    ratios: dict[str, float]
    orderings: list[tuple[str, float, float]]
    by_mode: dict[tuple[str, str], float] = field(default_factory=dict)
    still: dict[str, float] = field(default_factory=dict)
    """Mean still share per layout (over the four agents), where the model reports it."""

    def holds(self) -> dict[str, bool]:
        """Which ordering statements hold (a ratio: within 25 % of its value)."""
        out = {}
        for name, value, target in self.orderings:
            out[name] = value > 0 if target == 0 else abs(value / target - 1) <= 0.25
        return out


def figures(scores: Scores, targets: Targets, still: Scores | None = None) -> Figures:
    means_by_mode = mode_means(scores)
    means = {lay: statistics.fmean(means_by_mode[(lay, m)] for m in AGENTS)
             for lay in targets.layouts}
    first = targets.layouts[0]
    ratios = {f"{lay}/{first}": means[lay] / means[first] if means[first] else math.inf
              for lay in targets.layouts[1:]}
    orderings = [row for o in targets.orderings for row in _margin(means_by_mode,
                                                                   o["layout"], o)]
    shares: dict[str, float] = {}
    for lay in targets.still:
        values = [v for m in AGENTS for v in (still or {}).get((lay, m), [])
                  if not math.isnan(v)]
        if values:
            shares[lay] = statistics.fmean(values)
    return Figures(means, ratios, orderings, means_by_mode, shares)


STILL_WEIGHT = 10.0
"""A still share 0.1 off costs as much as a layout mean 32 % off."""


def loss(fig: Figures, targets: Targets) -> float:
    """Relative squared error of the means and ratios, plus hinges on the orderings.

    An ordering counts only when it fails or holds by less than 5 % of its layout's
    target mean; the medium ratio by its log error. A still share (0..1) counts
    `STILL_WEIGHT` times its squared error, where the model reports one.
    """
    total = sum(((fig.means[k] - v) / v) ** 2 for k, v in targets.means.items())
    total += sum(STILL_WEIGHT * (fig.still[k] - v) ** 2 for k, v in targets.still.items()
                 if k in fig.still)
    total += sum(4 * (fig.ratios[k] - v) ** 2 for k, v in targets.ratios().items())
    for name, value, target in fig.orderings:
        lay = name.split(":", 1)[0]
        scale = targets.means[lay]
        if target == 0:
            total += 2 * max(0.0, (0.05 * scale - value) / scale) ** 2
        else:
            ratio = value if math.isfinite(value) and value > 0 else 1e-3
            total += math.log(ratio / target) ** 2
    return round(total, 6)


# ----------------------------------------------------------------- fitting --

@dataclass(frozen=True)
class Knob:
    """One fitted number: a distribution field of one param, within bounds."""

    param: str
    field: str
    low: float
    high: float

    @property
    def name(self) -> str:
        return f"{self.param}.{self.field}"


DEFAULT_KNOBS: tuple[Knob, ...] = (
    Knob("skill", "mean", 0.05, 0.95), Knob("knowledge", "mean", 0.05, 0.95),
    Knob("trust", "mean", 0.1, 0.95), Knob("pace", "median", 0.25, 1.5),
    Knob("reading", "median", 0.01, 0.4), Knob("initiative", "median", 0.05, 4.0),
    Knob("learning", "mean", 0.05, 0.8),
)


def parse_knobs(text: str, spec: PopulationSpec) -> list[Knob]:
    """``skill.mean=0.05:0.95,pace.median=0.25:1.5`` (bounds optional: the defaults')."""
    known = {k.name: k for k in DEFAULT_KNOBS}
    out = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, _, bounds = part.partition("=")
        param, _, fld = name.partition(".")
        if param not in spec.params or not fld:
            raise ValueError(f"knob {name!r}: the population has no param {param!r}")
        if bounds:
            low, _, high = bounds.partition(":")
            out.append(Knob(param, fld, float(low), float(high)))
        elif name in known:
            out.append(known[name])
        else:
            raise ValueError(f"knob {name!r} needs bounds: {name}=LOW:HIGH")
    return out


@dataclass
class FitStep:
    values: dict[str, float]
    loss: float


@dataclass
class FitResult:
    spec: PopulationSpec
    loss: float
    history: list[FitStep]
    figures: Figures


Evaluate = Callable[[PopulationSpec], Figures]


def fit(start: PopulationSpec, knobs: Sequence[Knob], evaluate: Evaluate, targets: Targets,
        budget: int, step: float = 0.15,
        progress: Callable[[int, float, float], None] | None = None) -> FitResult:
    """Coordinate search within the knobs' bounds: try each knob up and down by `step`
    of its range, keep what lowers the loss, halve the step after a sweep without gain.

    `budget` counts evaluations (each one plays the whole design once).
    """
    def clip(knob: Knob, v: float) -> float:
        return min(knob.high, max(knob.low, v))

    spec = start
    for k in knobs:
        spec = spec.with_value(k.param, k.field, clip(k, spec.value(k.param, k.field)))
    best_fig = evaluate(spec)
    best = loss(best_fig, targets)
    history = [FitStep({k.name: spec.value(k.param, k.field) for k in knobs}, best)]
    used = 1
    while used < budget and step > 0.01:
        improved = False
        for k in knobs:
            for sign in (1, -1):
                if used >= budget:
                    break
                now = spec.value(k.param, k.field)
                trial = clip(k, now + sign * step * (k.high - k.low))
                if trial == now:
                    continue
                candidate = spec.with_value(k.param, k.field, trial)
                fig = evaluate(candidate)
                value = loss(fig, targets)
                used += 1
                history.append(FitStep({kk.name: candidate.value(kk.param, kk.field)
                                        for kk in knobs}, value))
                if progress is not None:
                    progress(used, value, min(best, value))
                if value < best:
                    spec, best, best_fig, improved = candidate, value, fig, True
                    break
        if not improved:
            step /= 2
    return FitResult(spec, best, history, best_fig)


def table(targets: Targets, fitted: Figures, validated: Figures | None
          ) -> list[tuple[str, str, str, str]]:
    """(figure, target, simulated on the fit seed, on the validation seed) rows."""
    def f(x: float) -> str:
        return "n/a" if math.isnan(x) else f"{x:.3g}" if math.isfinite(x) else "inf"

    rows = [(f"mean {lay}", f(v), f(fitted.means[lay]),
             f(validated.means[lay]) if validated else "") for lay, v in targets.means.items()]
    rows += [(f"ratio {k}", f(v), f(fitted.ratios[k]), f(validated.ratios[k]) if validated
              else "") for k, v in targets.ratios().items()]
    rows += [(f"still share {lay}", f(v), f(fitted.still.get(lay, math.nan)),
              f(validated.still.get(lay, math.nan)) if validated else "")
             for lay, v in targets.still.items()]
    holds_fit = fitted.holds()
    holds_val = validated.holds() if validated else {}
    for i, (name, value, target) in enumerate(fitted.orderings):
        want = "> 0" if target == 0 else f"~{target:g}"
        mark = {True: " ok", False: " NO"}
        val = ""
        if validated:
            vname, vvalue, _ = validated.orderings[i]
            val = f(vvalue) + mark[holds_val[vname]]
        rows.append((name, want, f(value) + mark[holds_fit[name]], val))
    return rows
