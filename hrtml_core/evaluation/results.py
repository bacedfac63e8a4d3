"""What an executor hands back for each trial: its id and figures, or why there are none."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class TrialResult:
    """A trial's id and figures, or the error that stopped it.

    `claimed`: another run had finished or was running these settings (its trial id, if
    finished, is `trial_id`); this run did not play them. `attempts`: how many times the
    executor started it (an executor that retries failed trials counts them).
    """

    key: str
    trial_id: int | None
    score: int = 0
    soups: int = 0
    wall_seconds: float = 0.0
    error: str | None = None
    claimed: bool = False
    attempts: int = 1


class TrialClaimed(Exception):
    """Another run holds the trial's settings (finished them, or is running them)."""

    def __init__(self, trial_id: int) -> None:
        super().__init__(f"trial {trial_id} holds these settings")
        self.trial_id = trial_id
