"""The `sim` population: participants drawn from the fitted distributions in population.json.

`population.json` is written by `hrtml calibrate` (docs/humans.md): the
distributions of the sim's parameters fitted to HRT-ML's study, with the fit's
record (targets, seeds, figures) in its `fit` section. `sample_population` draws
from it, or from another spec or file (`hrtml eval --population FILE`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field

from hrtml_core.evaluation.population import PopulationSpec, load_population
from hrtml_core.framework.humans import HumanSource
from hrtml_core.kitchen.layout import Layout
from hrtml_core.plugins import HrtmlPluginManager

POPULATION_FILE = Path(__file__).with_name("population.json")
"""The fitted population the default `hrtml eval` uses."""


class Participant(BaseModel):
    """One simulated participant: a registered human model and its params."""

    id: str
    model: str = "sim"
    params: dict[str, Any] = Field(default_factory=dict)

    def build(self, layout: Layout, seed: int = 0, chef: int | None = None, *,
              pm: HrtmlPluginManager) -> HumanSource:
        """This participant as a human source for one trial on `layout`."""
        return build_human(self.model, layout, seed, self.params, chef=chef, pm=pm)


def default_population() -> PopulationSpec:
    return load_population(POPULATION_FILE)


def sample_population(n: int, seed: int, spec: PopulationSpec | None = None,
                      population: str | Path | None = None) -> list[Participant]:
    """`n` participants from `spec`, the file `population`, or the fitted default."""
    if spec is None:
        spec = load_population(population) if population is not None else default_population()
    return [Participant(id=m.id, model=m.model, params=m.params)
            for m in spec.sample(n, seed, prefix=f"sim{seed}")]


def build_human(model: str, layout: Layout, seed: int = 0,
                params: dict[str, Any] | None = None, chef: int | None = None, *,
                pm: HrtmlPluginManager) -> HumanSource:
    """A registered human model by name; `chef` defaults to the chef the robot is not."""
    factory = pm.registry("human_model").get(model)
    return factory(layout, layout.seats.human if chef is None else chef, seed, params)
