"""Built-in simulated human partners: greedy, follower, sim; and a population sampler.

Every model is registered as ``factory(layout, chef, seed, params=None) -> HumanSource``
(`hrtml_core.framework.humans.HumanFactory`); `sim` also samples a population
(`SimHuman.sample_population`, which evaluation finds on the factory). See
docs/humans.md. These are simulations, not people.
"""

from __future__ import annotations

from hrtml_plugins.humans.base import SimulatedHuman
from hrtml_plugins.humans.models import FollowerHuman, GreedyHuman
from hrtml_plugins.humans.person import SimHuman, SimParams
from hrtml_plugins.humans.population import (
    POPULATION_FILE,
    Participant,
    build_human,
    default_population,
    sample_population,
)

from hrtml_core.framework.humans import HumanFactory
from hrtml_core.hookspecs import Register, hookimpl

__all__ = [
    "POPULATION_FILE", "FollowerHuman", "GreedyHuman", "HumanFactory", "Participant",
    "SimHuman", "SimParams", "SimulatedHuman", "build_human", "default_population",
    "register_human_models", "sample_population",
]


@hookimpl
def register_human_models(register: Register) -> None:
    for model in (GreedyHuman, FollowerHuman, SimHuman):
        register(model.name, model)
