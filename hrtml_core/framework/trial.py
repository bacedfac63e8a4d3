"""What defines a trial (`SessionConfig`) and what one returns (`TrialSummary`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel, Field


class SessionConfig(BaseModel):
    """What defines a trial."""

    layout: str = "easy"
    mode: str = "passive"
    backend: str = "rules"
    prompts: str | None = None
    """A registered prompt set or a folder; None: the default set (for backends that read
    prompts)."""
    planner: str = "greedy-dfs"
    human: str = "scripted"
    participant: str | None = None
    seed: int = 0
    seconds: float | None = Field(default=None, gt=0)
    """Trial length; None means the layout's own."""
    virtual_clock: bool = True
    suggest_every: float = Field(default=20.0, gt=0)
    judge: bool = False
    """Also ask the backend to judge subtask status each tick (HRT-ML's way); the events
    decide, and disagreements are logged."""
    ask_ahead: bool = True
    """Ask a slow backend for the robot's next subtask while it works on its current one
    (`framework.ahead`); inline backends (rules) are never asked ahead."""


@dataclass
class TrialSummary:
    trial_id: int | None
    layout: str
    mode: str
    score: int
    soups: int
    ticks: int
    robot_messages: int
    human_messages: int
    fallbacks: int
    calls: int
    wall_seconds: float
    status: str = "finished"
    extra: dict[str, Any] = field(default_factory=dict)
