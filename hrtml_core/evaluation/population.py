"""A population of simulated participants as data: one distribution per model parameter.

A population file (JSON) names the human model and, for each of its parameters,
a distribution participants are drawn from:

    {"model": "sim",
     "params": {"skill": {"beta": {"mean": 0.45, "concentration": 6}},
                "pace": {"lognormal": {"median": 0.55, "sigma": 0.3}},
                "learning": {"fixed": 0.3}},
     "fit": {...}}

`fit` is what `hrtml calibrate` adds: the targets, seeds, budget, and the
simulated figures next to the targets, so the file says how it was obtained.
Drawing needs no knowledge of the model, so the evaluation (which imports no
plugin) samples any model's population from its file.
"""

from __future__ import annotations

import json
import math
import random
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hrtml_core.errors import HrtmlError


class PopulationError(HrtmlError):
    """A population file that cannot be read or is not valid."""


class Beta(BaseModel):
    """Beta(mean * concentration, (1 - mean) * concentration), scaled to [low, high]."""

    model_config = ConfigDict(extra="forbid")
    mean: float = Field(gt=0, lt=1)
    concentration: float = Field(gt=0)
    low: float = 0.0
    high: float = 1.0

    def draw(self, rng: random.Random) -> float:
        x = rng.betavariate(self.mean * self.concentration,
                            (1 - self.mean) * self.concentration)
        return self.low + (self.high - self.low) * x


class LogNormal(BaseModel):
    """exp(N(log median, sigma)), clipped to [low, high]."""

    model_config = ConfigDict(extra="forbid")
    median: float = Field(gt=0)
    sigma: float = Field(default=0.3, ge=0)
    low: float = 0.0
    high: float = 1e6

    def draw(self, rng: random.Random) -> float:
        x = self.median * math.exp(rng.gauss(0.0, self.sigma)) if self.sigma else self.median
        return min(self.high, max(self.low, x))


class Distribution(BaseModel):
    """Exactly one of beta, lognormal, fixed."""

    model_config = ConfigDict(extra="forbid")
    beta: Beta | None = None
    lognormal: LogNormal | None = None
    fixed: float | int | None = None

    @model_validator(mode="after")
    def _one(self) -> Distribution:
        if sum(x is not None for x in (self.beta, self.lognormal, self.fixed)) != 1:
            raise ValueError("give exactly one of beta, lognormal, fixed")
        return self

    def draw(self, rng: random.Random) -> float | int:
        if self.fixed is not None:
            return self.fixed
        dist = self.beta or self.lognormal
        assert dist is not None
        return round(dist.draw(rng), 4)


class PopulationSpec(BaseModel):
    """The model that plays the participants and the distributions of its params."""

    model_config = ConfigDict(extra="forbid")
    model: str = "sim"
    description: str = ""
    params: dict[str, Distribution] = Field(default_factory=dict)
    fit: dict[str, Any] | None = None

    def sample(self, n: int, seed: int, prefix: str | None = None) -> list[Member]:
        """`n` participants; the same seed gives the same list (params drawn in name order)."""
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        rng = random.Random(seed)
        prefix = prefix or f"{self.model}{seed}"
        names = sorted(self.params)
        return [Member(id=f"{prefix}-{i:03d}", model=self.model,
                       params={k: self.params[k].draw(rng) for k in names}) for i in range(n)]

    def with_value(self, param: str, field: str, value: float) -> PopulationSpec:
        """A copy with one distribution's field set (`skill`, `mean`, 0.4)."""
        data = self.model_dump(exclude_none=True)
        dist = data["params"][param]
        kind = next(iter(dist))
        if kind == "fixed":
            dist["fixed"] = value
        else:
            dist[kind][field] = value
        return PopulationSpec.model_validate(data)

    def value(self, param: str, field: str) -> float:
        dist = self.params[param]
        if dist.fixed is not None:
            return float(dist.fixed)
        return float(getattr(dist.beta or dist.lognormal, field))


class Member(BaseModel):
    """One participant drawn from a population."""

    id: str
    model: str
    params: dict[str, Any]


def load_population(path: str | Path) -> PopulationSpec:
    """Read a population file; a missing or invalid file is one `PopulationError` line."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PopulationError(f"population file {path} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PopulationError(f"population file {path}: not readable JSON ({exc})") from None
    try:
        return PopulationSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"]) or "file"
        raise PopulationError(f"population file {path}: {where}: {err['msg']}") from None


def save_population(spec: PopulationSpec, path: str | Path) -> None:
    Path(path).write_text(json.dumps(spec.model_dump(exclude_none=True), indent=2) + "\n",
                          encoding="utf-8")
