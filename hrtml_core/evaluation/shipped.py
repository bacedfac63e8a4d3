"""Trials played where the store is not: rows kept in memory, shipped back, written by the driver.

An executor whose workers cannot (or should not) open the store, such as Ray's on other
machines, plays each trial with `play_in_memory`: the Session writes into a `ShippingSink`
and the worker returns a `PlayedTrial` (the trial's info, every tick record, its metrics).
The driver claims the trial's settings before it sends the task (`claim_ahead`), so two
runs of one plan still play each trial once, and writes what comes back with
`write_played`, or `write_failed` when the task gave up. The rows are the ones the local
executor writes as it goes, so reports and replays cannot tell the two apart.
"""

from __future__ import annotations

import time
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from hrtml_core.evaluation.plan import TrialSpec
from hrtml_core.evaluation.run import claim, end_metrics, open_session, with_eval
from hrtml_core.framework.records import TickRecord, TrialInfo
from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.store.rows import MetricValue
from hrtml_core.store.sqlite import Store

FAILURE_METRIC = "error"
"""The `trial_metrics` name under which a trial the executor gave up on keeps its error."""


class PlayedTrial(BaseModel):
    """A trial played into memory: everything the store would have been given."""

    model_config = ConfigDict(extra="forbid")
    key: str
    info: TrialInfo
    ticks: list[TickRecord] = Field(default_factory=list)
    score: int = 0
    soups: int = 0
    status: str = "finished"
    metrics: dict[str, MetricValue] = Field(default_factory=dict)
    wall_seconds: float = 0.0


class ShippingSink:
    """The Session's sink in a worker without a store: keeps the trial to send it back."""

    def __init__(self, spec: TrialSpec, human: Any) -> None:
        self.spec = spec
        self.human = human
        self.info: TrialInfo | None = None
        self.ticks: list[TickRecord] = []
        self.metrics: dict[str, MetricValue] = {}
        self.ended: tuple[int, int, str] | None = None

    def start_trial(self, info: TrialInfo) -> int:
        self.info = info
        return 1

    def record_tick(self, trial_id: int, record: TickRecord) -> None:
        self.ticks.append(record)

    def finish_trial(self, trial_id: int, score: int, soups: int,
                     status: str = "finished") -> None:
        self.metrics.update(end_metrics(self.human))
        self.ended = (score, soups, status)


def play_in_memory(spec: TrialSpec, pm: HrtmlPluginManager, backend: Any = None
                   ) -> PlayedTrial:
    """Play `spec` without a store; an error is raised (the executor decides on a retry)."""
    started = time.perf_counter()
    session, sink = open_session(spec, pm, lambda human: ShippingSink(spec, human),
                                 backend=backend)
    session.run()
    assert sink.info is not None and sink.ended is not None
    score, soups, status = sink.ended
    return PlayedTrial(key=spec.key, info=sink.info, ticks=sink.ticks, score=score,
                       soups=soups, status=status, metrics=sink.metrics,
                       wall_seconds=time.perf_counter() - started)


def provisional_info(spec: TrialSpec) -> TrialInfo:
    """The trial's info as the driver knows it before the Session runs (same settings key);
    `write_played` replaces it with the Session's own."""
    return TrialInfo(layout=spec.layout, mode=spec.mode, backend=spec.backend,
                     planner=spec.planner, human=spec.human, seed=spec.seed,
                     seconds=spec.seconds, ticks_planned=0, participant=spec.participant)


def claim_ahead(store: Store, spec: TrialSpec) -> int:
    """Claim the spec's settings for a trial played elsewhere (TrialClaimed: someone has)."""
    return claim(store, spec, provisional_info(spec))


def write_played(store: Store, trial_id: int, spec: TrialSpec, played: PlayedTrial) -> None:
    """Write a shipped trial into its claimed row: its info, ticks, metrics and end."""
    store.set_trial_info(trial_id, with_eval(spec, played.info))
    for record in played.ticks:
        store.record_tick(trial_id, record)
    store.record_metrics(trial_id, played.metrics)
    store.finish_trial(trial_id, played.score, played.soups, status=played.status)


def write_failed(store: Store, trial_id: int, error: str) -> None:
    """Close a claimed trial the executor gave up on as crashed, keeping its error (a rerun
    plays it again: crashed trials are not finished)."""
    store.record_metrics(trial_id, {FAILURE_METRIC: error[:2000]})
    store.finish_trial(trial_id, 0, 0, status="crashed")
