"""Running an evaluation's plan: the missing trials, by an executor, into one store, resumable.

`run_eval` finds the trials of a plan that the store does not already have
(through their settings keys) and hands them to an executor (`executor.py`; the
built-in ``local`` one runs them in parallel worker processes, each writing into
the same SQLite store through an `EvalSink`, with the pool machinery below).
The robot, its feedback modes and the session loop are the ones people play
with; only the human is simulated (see docs/evaluation.md).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrtml_core.evaluation.crn import seeded_backend
from hrtml_core.evaluation.executor import (
    DEFAULT_EXECUTOR,
    EvalJob,
    ExecutorOptions,
    TrialExecutor,
    build_executor,
)
from hrtml_core.evaluation.metrics import INITIAL_MODE, READING_TICKS
from hrtml_core.evaluation.plan import EvalError, TrialSpec
from hrtml_core.evaluation.results import TrialClaimed, TrialResult
from hrtml_core.framework.humans import ReadingHuman
from hrtml_core.framework.records import TickRecord, TrialInfo
from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.store.rows import MetricValue
from hrtml_core.store.sqlite import Store
from hrtml_core.store.texts import CallStorage, check_storage

STORE_COMMIT_EVERY = 50
STORE_TIMEOUT = 120.0
"""Seconds a worker waits for the write lock (WAL: one writer at a time, readers never wait)."""

MP_CONTEXT = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
"""Workers start with fork where there is one (measured faster: no re-import), else spawn."""


# -- running one trial (in a worker) -----------------------------------------------


class EvalSink:
    """The worker's `TrialSink` for the Session: ticks buffered, extras added, metrics kept.

    Ticks are held in memory and written `commit_every` at a time in one
    burst, so a worker holds SQLite's single write lock for a millisecond,
    not while it computes 50 ticks (with two workers writing to one file,
    that is the difference between running side by side and taking turns).
    A crash loses at most those ticks, as with `Store(commit_every=50)`.
    The per-trial metrics (reading time, an adaptive mode's first sub-mode)
    go into the store's `trial_metrics` just before the trial is marked
    finished, so a finished trial always has them.
    """

    def __init__(self, store: Store, spec: TrialSpec, human: Any) -> None:
        self.store = store
        self.spec = spec
        self.human = human
        self.buffer: list[tuple[int, TickRecord]] = []
        self.metrics: dict[str, MetricValue] = {}

    def start_trial(self, info: TrialInfo) -> int:
        """Claim the settings and start the trial (TrialClaimed if another run holds them)."""
        return claim(self.store, self.spec, info)

    def record_tick(self, trial_id: int, record: TickRecord) -> None:
        self.buffer.append((trial_id, record))
        if len(self.buffer) >= self.store.commit_every:
            self.flush()

    def flush(self) -> None:
        for trial_id, record in self.buffer:
            self.store.record_tick(trial_id, record)
        self.buffer.clear()
        self.store.flush()

    def finish_trial(self, trial_id: int, score: int, soups: int, status: str = "finished"
                     ) -> None:
        self.flush()
        self.metrics.update(end_metrics(self.human))
        self.store.record_metrics(trial_id, self.metrics)
        self.store.finish_trial(trial_id, score, soups, status=status)  # type: ignore[arg-type]


def with_eval(spec: TrialSpec, info: TrialInfo) -> TrialInfo:
    """The trial's info with the plan's extras (`extra["eval"]`: order, parameters)."""
    return info.model_copy(update={"extra": {**info.extra, "eval": spec.extra()}})


def claim(store: Store, spec: TrialSpec, info: TrialInfo) -> int:
    """Claim the spec's settings and start its trial: its id, or TrialClaimed when another
    run finished them (with the same participant parameters) or is running them."""
    params = _jsonable(spec.params)
    trial_id, holder = store.claim_trial(
        with_eval(spec, info), done=lambda row: row.settings.get("extra", {}).get(
            "eval", {}).get("params", params) == params)
    if trial_id is None:
        assert holder is not None
        raise TrialClaimed(holder)
    return trial_id


def reading_ticks_of(human: Any) -> int:
    """Ticks the human lost reading the robot's messages: only the human model knows
    (`ReadingHuman`), else 0."""
    return int(human.lost_ticks) if isinstance(human, ReadingHuman) else 0


HUMAN_METRIC = "human:"
"""Prefix of the `trial_metrics` a human model reports about itself (`time_use_of`)."""


def time_use_of(human: Any) -> dict[str, int]:
    """A model's own counts of where its ticks went (the `sim`'s `time_use()`), as
    `human:KEY` metrics; models without them report none. Read by bench/mode_effects.py."""
    report = getattr(human, "time_use", None)
    if not callable(report):
        return {}
    return {f"{HUMAN_METRIC}{k}": int(v) for k, v in report().items()}


def end_metrics(human: Any) -> dict[str, MetricValue]:
    """What a trial's human reports when it ends: reading time and its own time use
    (written by every sink, local or shipped to a cluster, so the stores agree)."""
    return {READING_TICKS: reading_ticks_of(human), **time_use_of(human)}


@dataclass
class Worker:
    """What a process running trials holds: its store connection and its plugin manager."""

    store: Store
    pm: HrtmlPluginManager


_worker: Worker | None = None
"""Set in pool workers by `_init_worker` (a worker process is its own process: one manager)."""
_parent: int | None = None
"""The evaluation's process id, in a pool worker."""


def _die_with_parent(parent: int) -> None:
    """A worker whose evaluation was killed stops too, rather than finish trials a rerun
    plays again: Linux sends it SIGTERM when its parent dies (elsewhere `_run_in_worker`
    checks the parent between trials)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)


def _init_worker(db: str, load_entry_points: bool, parent: int | None = None,
                 store_calls: CallStorage = "compact") -> None:
    """Each worker opens its own connection to the store (WAL; waits for the write lock)
    and builds its own plugin manager, as the CLI does in the parent."""
    global _worker, _parent
    from hrtml_core.plugins import get_plugin_manager

    if parent is not None:
        _parent = parent
        _die_with_parent(parent)

    _worker = Worker(Store(db, commit_every=STORE_COMMIT_EVERY, timeout=STORE_TIMEOUT,
                           calls=store_calls),
                     get_plugin_manager(load_entry_points=load_entry_points))


def _run_in_worker(spec: TrialSpec) -> TrialResult:
    assert _worker is not None, "not in an evaluation worker"
    if _parent is not None and os.getppid() != _parent:
        os._exit(1)  # orphaned: the evaluation is gone (no prctl on this system)
    return run_trial(spec, _worker.store, _worker.pm)


def build_human(spec: TrialSpec, layout: Any, pm: HrtmlPluginManager) -> Any:
    """The human source for a trial, from the `human_model` registry.

    A model that learns across a participant's trials (`experience_param`) is told
    `spec.experience`: the trials before the participant's *first* one on this layout,
    the same for all the layout's modes. The study randomised the order so that learning
    balances out over people; a simulation can instead hold it equal between the modes
    being compared (common random numbers), which removes most of the noise from the
    paired adaptive-minus-best difference while layouts still meet people at different
    points of their sequence."""
    factory = pm.registry("human_model").get(spec.human)
    params = spec.params
    experience = getattr(factory, "experience_param", None)
    if isinstance(experience, str):  # the model learns across a participant's trials
        seen = spec.order if spec.experience is None else spec.experience
        params = {**(params or {}), experience: seen}
    return factory(layout, layout.seats.human, spec.seed, params)


def open_session(spec: TrialSpec, pm: HrtmlPluginManager,
                 make_sink: Callable[[Any], Any] | None, backend: Any = None
                 ) -> tuple[Any, Any]:
    """The Session that plays `spec` and its sink, `make_sink(human)` (None: no sink).

    `backend`: a backend already built (an executor that wraps it); None resolves
    `spec.backend` as the Session does. The sink's `metrics` get an adaptive mode's first
    sub-mode."""
    from hrtml_core.framework.session import Session, SessionConfig
    from hrtml_core.kitchen.layout_files import load_layout

    layout = load_layout(spec.source or spec.layout)
    human = build_human(spec, layout, pm)
    config = SessionConfig(layout=spec.source or spec.layout, mode=spec.mode,
                           backend=spec.backend, planner=spec.planner, human=spec.human,
                           participant=spec.participant, seed=spec.seed,
                           seconds=spec.seconds)
    seeded = seeded_backend(spec.backend, spec.seed)
    if backend is None and seeded != spec.backend:  # each participant meets their own luck
        from hrtml_core.reasoning.select import resolve_backend

        backend = resolve_backend(seeded, pm)
    target = make_sink(human) if make_sink is not None else None
    session = Session(config, human, pm=pm, sink=target, layout=layout, backend=backend)
    initial = session.mode.current()
    if target is not None and initial != spec.mode:
        target.metrics[INITIAL_MODE] = initial  # an adaptive mode's first sub-mode
    return session, target


def run_trial(spec: TrialSpec, store: Store | None, pm: HrtmlPluginManager) -> TrialResult:
    """Play one trial into the store; an error is returned, not raised (the run goes on)."""
    started = time.perf_counter()
    try:
        session, _ = open_session(spec, pm, None if store is None else
                                  (lambda human: EvalSink(store, spec, human)))
        summary = session.run()
    except TrialClaimed as claimed:
        return TrialResult(key=spec.key, trial_id=claimed.trial_id, claimed=True,
                           wall_seconds=time.perf_counter() - started)
    except Exception as error:  # noqa: BLE001 - one broken trial must not stop the evaluation
        return TrialResult(key=spec.key, trial_id=None, error=f"{type(error).__name__}: {error}",
                           wall_seconds=time.perf_counter() - started)
    return TrialResult(key=spec.key, trial_id=summary.trial_id, score=summary.score,
                       soups=summary.soups, wall_seconds=time.perf_counter() - started)


# -- running the plan -----------------------------------------------------------


@dataclass
class EvalRun:
    """What `run_eval` did: the plan, which trials it ran or skipped, and how long it took."""

    db: str
    plan: list[TrialSpec]
    trial_ids: list[int] = field(default_factory=list)
    ran: int = 0
    skipped: int = 0
    claimed_elsewhere: int = 0
    """Trials another run of the same plan finished or was running when this one came to them."""
    failed: list[tuple[TrialSpec, str]] = field(default_factory=list)
    crashed_marked: list[int] = field(default_factory=list)
    abandoned_marked: list[int] = field(default_factory=list)
    seconds: float = 0.0
    workers: int = 1
    context: str = MP_CONTEXT
    executor: str = DEFAULT_EXECUTOR


def default_workers() -> int:
    """As many workers as CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _already_done(store: Store, spec: TrialSpec) -> int | None:
    """The finished trial with this spec's settings (and the same participant parameters)."""
    trial_id = store.find_finished(spec.key)
    if trial_id is None:
        return None
    stored = store.trial(trial_id).settings.get("extra", {}).get("eval", {})
    if "params" in stored and stored["params"] != _jsonable(spec.params):
        return None  # the same participant id with other parameters: a different person
    return trial_id


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value))


def run_eval(plan: Sequence[TrialSpec], db: str | Path, *, pm: HrtmlPluginManager,
             workers: int | None = None,
             context: str | None = None,
             progress: Callable[[int, int], None] | None = None,
             executor: TrialExecutor | None = None,
             store_calls: CallStorage = "compact") -> EvalRun:
    """Play the trials of `plan` that `db` does not have yet; return what happened.

    Trials a dead process left running are marked crashed first and run again. Each
    trial's settings are claimed in the store before it runs (`Store.claim_trial`), so
    two runs of one plan on one store at once play every trial once between them.
    `progress(done, total)` is called as trials finish (skipped ones count as done).
    `executor` plays the missing trials (default: the ``local`` executor with `workers`
    and `context`; `workers=1` runs in this process, which is also what tests use to
    debug a trial). `store_calls`: how backend calls are kept (store/texts.py).
    """
    db = str(db)
    if db == ":memory:" or db.startswith("file::memory:"):
        raise EvalError("--db :memory: cannot hold an evaluation (each worker would get its "
                        "own empty database, and nothing would be kept): give a file")
    if workers is not None and workers < 1:
        raise EvalError(f"--workers must be at least 1, not {workers}")
    check_storage(store_calls)
    if executor is None:
        executor = build_executor(DEFAULT_EXECUTOR, ExecutorOptions(
            workers=workers, context=context), pm)
    run = EvalRun(db=db, plan=list(plan), workers=executor.workers,
                  context=context or MP_CONTEXT, executor=executor.name)
    started = time.perf_counter()
    by_key: dict[str, int] = {}
    with Store(db, timeout=STORE_TIMEOUT) as store:
        run.crashed_marked = store.mark_crashed_trials()
        pending: list[TrialSpec] = []
        seen: set[str] = set()
        for spec in plan:
            if spec.key in seen:
                continue
            seen.add(spec.key)
            done = _already_done(store, spec)
            if done is None:
                pending.append(spec)
            else:
                by_key[spec.key] = done
    run.skipped = len(by_key)
    total = len(seen)
    finished = run.skipped
    if progress is not None:
        progress(finished, total)

    def store_has_finished(trial_id: int) -> bool:
        with Store(db, timeout=STORE_TIMEOUT) as store:
            return store.trial(trial_id).status == "finished"

    specs = {s.key: s for s in pending}
    retry: list[TrialSpec] = []

    def collect(results: Iterable[TrialResult], last: bool) -> None:
        nonlocal finished
        for result in results:
            if result.claimed:
                if result.trial_id is not None and store_has_finished(result.trial_id):
                    by_key[result.key] = result.trial_id
                elif not last:  # running elsewhere: after this pass, look again
                    retry.append(specs[result.key])
                    continue
                run.claimed_elsewhere += 1
            elif result.error is not None or result.trial_id is None:
                run.failed.append((specs[result.key], result.error or "no trial id"))
            else:
                by_key[result.key] = result.trial_id
                run.ran += 1
            finished += 1
            if progress is not None:
                progress(finished, total)

    job = EvalJob(db=db, pm=pm, store_calls=store_calls)
    if pending:
        try:
            collect(executor.run(pending, job), last=False)
        finally:
            executor.close()
        run.workers = executor.workers  # a joined cluster's CPUs are known once connected
        # Trials a killed earlier run left 'running' (its processes were still exiting when
        # this run started) are abandoned now, and the ones this run skipped for them played.
        with open_store(job) as store:
            run.abandoned_marked = store.mark_abandoned(s.key for s in pending)
            collect((run_trial(spec, store, pm) for spec in retry), last=True)
    run.trial_ids = [by_key[s.key] for s in plan if s.key in by_key]
    run.trial_ids = list(dict.fromkeys(run.trial_ids))
    run.seconds = time.perf_counter() - started
    return run


def open_store(job: EvalJob) -> Store:
    """The store as an evaluation writes it: ticks committed in groups, calls kept as told."""
    return Store(job.db, commit_every=STORE_COMMIT_EVERY, timeout=STORE_TIMEOUT,
                 calls=job.store_calls)
