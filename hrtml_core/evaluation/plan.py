"""The plan of an evaluation: participants, their trials, orders and seeds, checked names.

The paper's design is participants x feedback modes x layouts, each
participant's trials in a randomized order; `plan_trials` lists those
trials, each with the settings key that makes a run resumable.

Participants come from the `human_model` registry: a model whose factory
offers `sample_population(n, seed)` (the built-in `sim`) is sampled as a
population, each participant with its own parameters; any other model is
n participants of that model (see `hrtml_core.framework.humans`).
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass
from hashlib import sha256
from pathlib import Path
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.framework.humans import population_sampler
from hrtml_core.framework.records import settings_key
from hrtml_core.plugins import HrtmlPluginManager

DEFAULT_LAYOUTS: tuple[str, ...] = ("easy", "medium", "hard")
MODE_ORDER: tuple[str, ...] = ("inactive", "passive", "active", "superactive", "adaptive")
"""HRT-ML's four agents (IFA, PFA, AFA, SFA) and the adaptive one; also the report's order."""
DEFAULT_MODES = MODE_ORDER
DEFAULT_PARTICIPANTS = 16
DEFAULT_HUMANS = "sim"
"""`--humans sim`: the sim model's sampled population (each participant its own parameters)."""


class EvalError(HrtmlError):
    """An evaluation that cannot run as asked (unknown layout, mode, human model...)."""


@dataclass(frozen=True)
class Participant:
    """A simulated participant: an id, the human model that plays it and its parameters."""

    id: str
    model: str
    params: dict[str, Any] | None = None
    seed: int = 0


@dataclass(frozen=True)
class TrialSpec:
    """One trial of the plan; the first eight fields are its settings key."""

    layout: str
    mode: str
    human: str
    participant: str
    seed: int
    seconds: float
    backend: str
    planner: str
    params: dict[str, Any] | None = None
    order: int = 0
    """Its place in the participant's randomized sequence (0 first)."""
    experience: int | None = None
    """Trials the participant played before their first one on this layout: what a
    learning human model is told (`build_human`), the same for every mode of the layout,
    so the modes meet the same person (common random numbers). None: `order`."""
    source: str = ""
    """Where to load the layout from (a built-in name or a file); `layout` is its name."""

    @property
    def key(self) -> str:
        return settings_key(layout=self.layout, mode=self.mode, human=self.human,
                            participant=self.participant, seed=self.seed,
                            seconds=self.seconds, backend=self.backend, planner=self.planner)

    def extra(self) -> dict[str, Any]:
        """What the store keeps with the trial besides its key (`TrialInfo.extra["eval"]`)."""
        return {"order": self.order, "experience": self.experience, "params": self.params}


def derive_seed(*parts: object) -> int:
    """A stable 31-bit seed from the parts (not Python's salted `hash`)."""
    text = ":".join(str(p) for p in parts)
    return int.from_bytes(sha256(text.encode()).digest()[:4], "big") & 0x7FFFFFFF


def participants(n: int, humans: str, seed: int, *, pm: HrtmlPluginManager,
                 population: str | Path | None = None) -> list[Participant]:
    """The simulated participants: a sampled population or n copies of one model.

    `population` is a population file (`evaluation.population`): its model plays every
    participant, each with params drawn from it. Otherwise
    `humans` names a registered `human_model`; if its factory can sample a
    population (`sample_population`), each participant gets its own
    parameters. Each participant has its own seed, used for the human model
    and the robot in all of its trials, so modes are compared on the same
    simulated person.
    """
    if n < 1:
        raise EvalError(f"--participants must be at least 1, not {n}")
    models = pm.registry("human_model")
    if population is not None:  # a population file names its model
        from hrtml_core.evaluation.population import load_population

        spec = load_population(population)
        models.get(spec.model)
        return [Participant(id=m.id, model=m.model, params=m.params,
                            seed=derive_seed(seed, m.id))
                for m in spec.sample(n, seed, prefix=f"{spec.model}{seed}")]
    sample = population_sampler(models.get(humans))  # an unknown name lists the known ones
    if sample is not None:
        people = sample(n, seed)
        for model in {p.model for p in people}:
            models.get(model)  # fail here, not in every worker
        return [Participant(id=str(p.id), model=str(p.model),
                            params=dict(p.params) if p.params else None,
                            seed=derive_seed(seed, p.id)) for p in people]
    width = max(2, len(str(n)))
    return [Participant(id=f"P{i:0{width}d}", model=humans, params=None,
                        seed=derive_seed(seed, f"P{i:0{width}d}")) for i in range(1, n + 1)]


def trial_order(participant: Participant, layouts: Sequence[str], modes: Sequence[str],
                seed: int) -> list[tuple[str, str]]:
    """The participant's (layout, mode) scenarios in a seeded random order, as in the paper."""
    scenarios = [(layout, mode) for layout in layouts for mode in modes]
    random.Random(derive_seed(seed, "order", participant.id)).shuffle(scenarios)
    return scenarios


def plan_trials(layouts: Sequence[str], modes: Sequence[str], people: Sequence[Participant],
                *, seed: int = 0, seconds: float | None = None, backend: str = "rules",
                planner: str = "greedy-dfs") -> list[TrialSpec]:
    """Every trial of the design, participant by participant, each in its own order."""
    from hrtml_core.kitchen.layout_files import load_layout

    lengths: dict[str, float] = {}
    names: dict[str, str] = {}
    for source in layouts:
        layout = load_layout(source)
        names[source] = layout.name  # what the store records (a file's layout, its name)
        lengths[source] = float(seconds) if seconds is not None else float(
            layout.trial.seconds)
    plan: list[TrialSpec] = []
    for person in people:
        scenarios = trial_order(person, layouts, modes, seed)
        first: dict[str, int] = {}
        for order, (source, _) in enumerate(scenarios):
            first.setdefault(source, order)
        for order, (source, mode) in enumerate(scenarios):
            plan.append(TrialSpec(layout=names[source], mode=mode, human=person.model,
                                  participant=person.id, seed=person.seed,
                                  seconds=lengths[source], backend=backend, planner=planner,
                                  params=person.params, order=order,
                                  experience=first[source], source=source))
    return plan


def check_names(layouts: Sequence[str], modes: Sequence[str], humans: str, backend: str,
                planner: str, *, pm: HrtmlPluginManager, skip_missing_modes: bool = False
                ) -> tuple[list[str], list[str]]:
    """Fail early, with the known names, on anything the workers could not build.

    Returns the modes to run and the modes left out: with `skip_missing_modes`
    an unregistered mode (say `adaptive` before its plugin is installed) is
    left out instead of being an error.
    """
    from hrtml_core.kitchen.layout_files import load_layout

    if not layouts:
        raise EvalError("no layouts to evaluate")
    for name in layouts:
        load_layout(name)  # a LayoutError names the file and the problem
    known = pm.registry("feedback_mode")
    kept, skipped = [], []
    for mode in modes:
        if mode in known:
            kept.append(mode)
        elif skip_missing_modes:
            skipped.append(mode)
        else:
            known.get(mode)  # raises, listing the known ones
    if not kept:
        raise EvalError("no feedback modes to evaluate (registered: "
                        f"{', '.join(known.names())})")
    from hrtml_core.reasoning.select import choose

    choose(backend, pm)  # every --llm form (rules, local:PATH, provider/model...) or an error
    pm.registry("planner").get(planner)
    pm.registry("human_model").get(humans)
    return kept, skipped
