"""Where a Session writes what happens: the `TrialSink` protocol and a sink in memory.

The Session hands each tick's records to a sink instead of calling the store,
so a trial runs with a database (`hrtml_core.store.Store` implements this
protocol), with a memory sink (tests, evaluation workers that send rows to the
parent), or with none at all.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from hrtml_core.framework.records import TickRecord, TrialInfo


@runtime_checkable
class TrialSink(Protocol):
    def start_trial(self, info: TrialInfo) -> int:
        """Open a trial; returns its id."""

    def record_tick(self, trial_id: int, record: TickRecord) -> None:
        """Write one tick and everything that happened in it."""

    def finish_trial(self, trial_id: int, score: int, soups: int,
                     status: str = "finished") -> None:
        """Close a trial with its result and how it ended."""


@dataclass
class MemoryTrial:
    info: TrialInfo
    ticks: list[TickRecord] = field(default_factory=list)
    status: str = "running"
    score: int = 0
    soups: int = 0


@dataclass
class MemorySink:
    """Keeps every trial in memory: for tests and for runs that need no file."""

    trials: list[MemoryTrial] = field(default_factory=list)

    def start_trial(self, info: TrialInfo) -> int:
        self.trials.append(MemoryTrial(info))
        return len(self.trials)

    def record_tick(self, trial_id: int, record: TickRecord) -> None:
        self.trials[trial_id - 1].ticks.append(record)

    def finish_trial(self, trial_id: int, score: int, soups: int,
                     status: str = "finished") -> None:
        trial = self.trials[trial_id - 1]
        trial.status, trial.score, trial.soups = status, score, soups
