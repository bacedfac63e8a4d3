"""A population of simulated participants, sampled from stated priors.

A study with simulated humans should not rest on one hand-picked partner:
`sample_population` draws each participant's settings from the priors in
`PopulationSpec` (documented in docs/humans.md), reproducibly from a seed.
"""

from __future__ import annotations

import random
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from hrtml_core.framework.humans import HumanSource
from hrtml_core.kitchen.layout import Layout
from hrtml_core.plugins import HrtmlPluginManager


class Participant(BaseModel):
    """One simulated participant: a registered human model and its params."""

    id: str
    model: str = "sim"
    params: dict[str, Any] = Field(default_factory=dict)

    def build(self, layout: Layout, seed: int = 0, chef: int | None = None, *,
              pm: HrtmlPluginManager) -> HumanSource:
        """This participant as a human source for one trial on `layout`."""
        return build_human(self.model, layout, seed, self.params, chef=chef, pm=pm)


class PopulationSpec(BaseModel):
    """The priors participants are drawn from (Beta(a, b) shapes; an inclusive int range)."""

    model_config = ConfigDict(extra="forbid")

    skill: tuple[float, float] = (5.0, 2.0)
    """Beta(5, 2): mean 0.71, most players decent, a few poor."""
    compliance: tuple[float, float] = (4.0, 2.0)
    """Beta(4, 2): mean 0.67, usually goes along with the robot."""
    reading_ticks: tuple[int, int] = (1, 4)
    """Uniform integers 1..4: 0.25 to 1 s per message at 0.25 s ticks."""
    initiative: tuple[float, float] = (1.5, 8.0)
    """Beta(1.5, 8): mean 0.16 per second, most rarely talk, some chat a lot."""

    @field_validator("skill", "compliance", "initiative")
    @classmethod
    def _positive(cls, shape: tuple[float, float]) -> tuple[float, float]:
        if min(shape) <= 0:
            raise ValueError(f"Beta shapes must be positive, got {shape}")
        return shape

    @model_validator(mode="after")
    def _range(self) -> PopulationSpec:
        low, high = self.reading_ticks
        if not 0 <= low <= high <= 40:
            raise ValueError(f"reading_ticks must be 0 <= low <= high <= 40, got "
                             f"{self.reading_ticks}")
        return self


def sample_population(n: int, seed: int, spec: PopulationSpec | None = None
                      ) -> list[Participant]:
    """`n` sim participants drawn from `spec` (defaults: `PopulationSpec()`); same seed, same list."""
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    spec = spec or PopulationSpec()
    rng = random.Random(seed)
    people = []
    for i in range(n):
        params = {
            "skill": round(rng.betavariate(*spec.skill), 4),
            "compliance": round(rng.betavariate(*spec.compliance), 4),
            "reading_ticks": rng.randint(*spec.reading_ticks),
            "initiative": round(rng.betavariate(*spec.initiative), 4),
        }
        people.append(Participant(id=f"sim{seed}-{i:03d}", model="sim", params=params))
    return people


def build_human(model: str, layout: Layout, seed: int = 0,
                params: dict[str, Any] | None = None, chef: int | None = None, *,
                pm: HrtmlPluginManager) -> HumanSource:
    """A registered human model by name; `chef` defaults to the chef the robot is not."""
    factory = pm.registry("human_model").get(model)
    return factory(layout, layout.seats.human if chef is None else chef, seed, params)
