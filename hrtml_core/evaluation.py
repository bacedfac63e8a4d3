"""Headless evaluation: HRT-ML's study design played by simulated humans (`hrtml eval`).

The paper's design is participants x feedback modes x layouts, each
participant's trials in a randomized order. Here a *plan* lists those trials
(`plan_trials`), `run_eval` plays the ones the store does not already have
(resumable through the trials' settings keys) in parallel worker processes,
each writing into the same SQLite store, and `summarize` recomputes the
per-layout, per-mode figures from the store alone (see docs/evaluation.md).

The robot, its feedback modes and the session loop are the ones people play
with; only the human is simulated. Results are simulations, not a study.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import random
import sqlite3
import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from hashlib import sha256
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hrtml_core.errors import HrtmlError

if TYPE_CHECKING:
    from hrtml_core.plugins import HrtmlPluginManager

DEFAULT_LAYOUTS: tuple[str, ...] = ("easy", "medium", "hard")
MODE_ORDER: tuple[str, ...] = ("inactive", "passive", "active", "superactive", "adaptive")
"""HRT-ML's four agents (IFA, PFA, AFA, SFA) and the adaptive one; also the report's order."""
DEFAULT_MODES = MODE_ORDER
DEFAULT_PARTICIPANTS = 16
POPULATION_MODEL = "sim"
"""`--humans sim` samples a population (each participant its own parameters)."""

METRIC_PREFIX = "metric:"
"""Per-trial metrics the store has no column for go into `survey_answers` under this prefix."""
READING_TICKS = METRIC_PREFIX + "reading_ticks"
INITIAL_MODE = METRIC_PREFIX + "initial_mode"

STORE_COMMIT_EVERY = 50
STORE_TIMEOUT = 120.0
"""Seconds a worker waits for the write lock (WAL: one writer at a time, readers never wait)."""

MP_CONTEXT = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
"""Workers start with fork where there is one (measured faster: no re-import), else spawn."""


class EvalError(HrtmlError):
    """An evaluation that cannot run as asked (unknown layout, mode, human model...)."""


# -- the plan ------------------------------------------------------------------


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
    source: str = ""
    """Where to load the layout from (a built-in name or a file); `layout` is its name."""

    @property
    def key(self) -> str:
        from hrtml_core.store import settings_key

        return settings_key(layout=self.layout, mode=self.mode, human=self.human,
                            participant=self.participant, seed=self.seed,
                            seconds=self.seconds, backend=self.backend, planner=self.planner)

    def extra(self) -> dict[str, Any]:
        """What the store keeps with the trial besides its key (`TrialInfo.extra["eval"]`)."""
        return {"order": self.order, "params": self.params}


def derive_seed(*parts: object) -> int:
    """A stable 31-bit seed from the parts (not Python's salted `hash`)."""
    text = ":".join(str(p) for p in parts)
    return int.from_bytes(sha256(text.encode()).digest()[:4], "big") & 0x7FFFFFFF


def participants(n: int, humans: str, seed: int, *,
                 pm: HrtmlPluginManager) -> list[Participant]:
    """The simulated participants: a sampled population (`sim`) or n copies of one model.

    Each participant has its own seed, used for the human model and the robot
    in all of its trials, so modes are compared on the same simulated person.
    """
    if n < 1:
        raise EvalError(f"--participants must be at least 1, not {n}")
    if humans == POPULATION_MODEL:
        try:
            from hrtml_plugins.humans import sample_population
        except ImportError as error:
            raise EvalError("the simulated population (hrtml_plugins.humans."
                            f"sample_population) is not available: {error}") from None
        people = sample_population(n, seed)
        for model in {p.model for p in people}:
            pm.registry("human_model").get(model)  # fail here, not in every worker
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
        for order, (source, mode) in enumerate(trial_order(person, layouts, modes, seed)):
            plan.append(TrialSpec(layout=names[source], mode=mode, human=person.model,
                                  participant=person.id, seed=person.seed,
                                  seconds=lengths[source], backend=backend, planner=planner,
                                  params=person.params, order=order, source=source))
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
    if humans != POPULATION_MODEL:
        pm.registry("human_model").get(humans)
    return kept, skipped


# -- running one trial (in a worker) -----------------------------------------------


@dataclass
class TrialResult:
    """What a worker hands back: the trial's id and figures, or the error that stopped it."""

    key: str
    trial_id: int | None
    score: int = 0
    soups: int = 0
    wall_seconds: float = 0.0
    error: str | None = None


class _EvalStore:
    """The worker's store as the Session sees it: ticks buffered, extras added, metrics kept.

    Ticks are held in memory and written `commit_every` at a time in one
    burst, so a worker holds SQLite's single write lock for a millisecond,
    not while it computes 50 ticks (with two workers writing to one file,
    that is the difference between running side by side and taking turns).
    A crash loses at most those ticks, as with `Store(commit_every=50)`.
    The per-trial metrics (reading time, an adaptive mode's first sub-mode)
    go into `survey_answers` just before the trial is marked finished, so a
    finished trial always has them.
    """

    def __init__(self, store: Any, spec: TrialSpec, human: Any) -> None:
        self.store = store
        self.spec = spec
        self.human = human
        self.buffer: list[tuple[int, Any]] = []
        self.metrics: dict[str, float | str] = {}

    def start_trial(self, info: Any) -> int:
        info = info.model_copy(update={"extra": {**info.extra, "eval": self.spec.extra()}})
        return int(self.store.start_trial(info))

    def record_tick(self, trial_id: int, record: Any) -> None:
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
        self.metrics[READING_TICKS] = reading_ticks_of(self.human)
        for question, value in self.metrics.items():
            self.store.add_survey_answer(self.spec.participant, question, value,
                                         trial_id=trial_id)
        self.store.finish_trial(trial_id, score, soups, status=status)  # type: ignore[arg-type]


READING_ATTRIBUTES = ("reading_ticks_spent", "lost_ticks")
"""Where a human model reports the ticks it lost reading the robot (first one present)."""


def reading_ticks_of(human: Any) -> int:
    """Ticks the human lost reading the robot's messages: only the human model knows (else 0)."""
    for name in READING_ATTRIBUTES:
        value = getattr(human, name, None)
        if isinstance(value, int | float):
            return int(value)
    return 0


_worker_store: Any = None
_worker_pm: Any = None


def _init_worker(db: str, pm: HrtmlPluginManager | None = None) -> None:
    """Each worker opens its own connection to the store (WAL; waits for the write lock)
    and has its plugin manager: the parent's, inherited through fork, or its own."""
    global _worker_store, _worker_pm
    from hrtml_core.plugins import get_plugin_manager
    from hrtml_core.store import Store

    _worker_store = Store(db, commit_every=STORE_COMMIT_EVERY, timeout=STORE_TIMEOUT)
    _worker_pm = pm if pm is not None else get_plugin_manager()


def build_human(spec: TrialSpec, layout: Any, pm: HrtmlPluginManager) -> Any:
    """The human source for a trial, from the `human_model` registry."""
    factory = pm.registry("human_model").get(spec.human)
    return factory(layout, 1 - layout.robot, spec.seed, spec.params)


def run_trial(spec: TrialSpec, store: Any | None = None,
              pm: HrtmlPluginManager | None = None) -> TrialResult:
    """Play one trial into the store; an error is returned, not raised (the run goes on)."""
    from hrtml_core.framework.session import Session, SessionConfig
    from hrtml_core.kitchen.layout_files import load_layout

    store = store if store is not None else _worker_store
    pm = pm if pm is not None else _worker_pm
    started = time.perf_counter()
    try:
        layout = load_layout(spec.source or spec.layout)
        human = build_human(spec, layout, pm)
        config = SessionConfig(layout=spec.source or spec.layout, mode=spec.mode,
                               backend=spec.backend, planner=spec.planner, human=spec.human,
                               participant=spec.participant, seed=spec.seed,
                               seconds=spec.seconds)
        target = _EvalStore(store, spec, human) if store is not None else None
        session = Session(config, human, store=target, layout=layout, pm=pm)
        initial = session.mode.current()
        if target is not None and initial != spec.mode:
            target.metrics[INITIAL_MODE] = initial  # an adaptive mode's first sub-mode
        summary = session.run()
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
    failed: list[tuple[TrialSpec, str]] = field(default_factory=list)
    crashed_marked: list[int] = field(default_factory=list)
    seconds: float = 0.0
    workers: int = 1
    context: str = MP_CONTEXT


def default_workers() -> int:
    """As many workers as CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _already_done(store: Any, spec: TrialSpec) -> int | None:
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
             progress: Callable[[int, int], None] | None = None) -> EvalRun:
    """Play the trials of `plan` that `db` does not have yet; return what happened.

    Trials a dead process left running are marked crashed first and run again.
    `progress(done, total)` is called as trials finish (skipped ones count as done).
    `workers=1` runs in this process (no pool), which is also what tests use
    to debug a trial.
    """
    from hrtml_core.store import Store

    db = str(db)
    workers = workers or default_workers()
    if workers < 1:
        raise EvalError(f"--workers must be at least 1, not {workers}")
    run = EvalRun(db=db, plan=list(plan), workers=workers, context=context or MP_CONTEXT)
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

    def collect(results: Iterable[TrialResult]) -> None:
        nonlocal finished
        specs = {s.key: s for s in pending}
        for result in results:
            finished += 1
            if result.error is not None or result.trial_id is None:
                run.failed.append((specs[result.key], result.error or "no trial id"))
            else:
                by_key[result.key] = result.trial_id
                run.ran += 1
            if progress is not None:
                progress(finished, total)

    if pending:
        if workers == 1 or len(pending) == 1:
            with Store(db, commit_every=STORE_COMMIT_EVERY, timeout=STORE_TIMEOUT) as store:
                collect(run_trial(spec, store, pm) for spec in pending)
        else:
            ctx = multiprocessing.get_context(run.context)
            with ctx.Pool(min(workers, len(pending)), initializer=_init_worker,
                          initargs=(db, pm if run.context == "fork" else None)) as pool:
                collect(pool.imap_unordered(run_trial, pending, chunksize=1))
                pool.close()
                pool.join()
    run.trial_ids = [by_key[s.key] for s in plan if s.key in by_key]
    run.trial_ids = list(dict.fromkeys(run.trial_ids))
    run.seconds = time.perf_counter() - started
    return run


# -- reading results back ---------------------------------------------------------


@dataclass
class TrialMetrics:
    """One trial's figures, all recomputed from the store (the rows of trials.csv)."""

    id: int
    layout: str
    mode: str
    human: str
    participant: str | None
    seed: int
    status: str
    score: int
    soups: int
    ticks: int
    robot_messages: int
    human_messages: int
    fallbacks: int
    reading_ticks: float | None
    """None where nothing reported it (people, or a human model without reading time)."""
    simulated: bool = True
    mode_share: dict[str, float] = field(default_factory=dict)
    """Share of the trial's ticks spent in each (sub-)mode; a fixed mode is all itself."""
    timeline: list[tuple[int, int, str]] = field(default_factory=list)
    """(start tick, end tick, mode) segments, from `mode_switches`."""
    switches: int = 0
    tick_seconds: float | None = None

    def csv_row(self) -> dict[str, Any]:
        row = asdict(self)
        return {name: row[name] for name in CSV_COLUMNS}


CSV_COLUMNS: tuple[str, ...] = ("id", "layout", "mode", "human", "participant", "seed", "score",
                                "soups", "robot_messages", "human_messages", "fallbacks",
                                "reading_ticks")

SIMULATED_HUMANS = frozenset({"scripted", "greedy", "follower", "sim"})
"""Human names known to be simulated, besides every registered `human_model`."""


def simulated_names(pm: HrtmlPluginManager | None = None) -> frozenset[str]:
    """The human names that mean a simulated partner: built-in ones and registered models.

    Without `pm` a manager is built for the purpose (report.write_report passes none yet)."""
    from hrtml_core.plugins import get_plugin_manager

    try:
        pm = pm if pm is not None else get_plugin_manager()
        return SIMULATED_HUMANS | frozenset(pm.registry("human_model").names())
    except HrtmlError:
        return SIMULATED_HUMANS


def _connect_readonly(db: str) -> sqlite3.Connection:
    """A read-only connection for the aggregate queries (after `Store` checked the file)."""
    uri = Path(db).resolve().as_uri() + "?mode=ro"
    conn = sqlite3.connect(uri, uri=True, timeout=STORE_TIMEOUT)
    conn.row_factory = sqlite3.Row
    return conn


def open_store_checked(db: str | Path) -> str:
    """Check that `db` is an existing hrtml store (one clear error if not); return its path."""
    from hrtml_core.store import Store

    path = Path(db)
    if not path.exists():
        raise EvalError(f"no store at {path}: the file does not exist")
    if path.is_dir():
        raise EvalError(f"{path} is a directory, not a store file")
    Store(path).close()  # raises StoreError for a file that is not an hrtml store
    return str(path)


def _timeline(ticks: int, mode: str, initial: str | None,
              switches: list[tuple[int, str, str]]) -> list[tuple[int, int, str]]:
    if not switches:
        return [(0, ticks, initial or mode)] if ticks else []
    segments: list[tuple[int, int, str]] = []
    start, current = 0, initial or switches[0][1]
    for tick, _from, to in switches:
        if tick > start:
            segments.append((start, tick, current))
        start, current = tick, to
    if ticks > start:
        segments.append((start, ticks, current))
    return segments


def trial_metrics(db: str | Path, trial_ids: Sequence[int] | None = None,
                  status: str | None = "finished",
                  simulated: frozenset[str] | None = None) -> list[TrialMetrics]:
    """Per-trial figures for the given trials (None: every trial with `status`), in id order.

    One aggregate query per table, so a store of thousands of trials reads in
    a blink; robot messages are `messages` rows sent by the robot, fallbacks
    `backend_calls` rows marked fallback, reading time the `metric:` answer.
    A trial is simulated if `hrtml eval` wrote it or its human is a simulated
    model's name (`simulated`, default `simulated_names()`); else from people.
    """
    simulated = simulated if simulated is not None else simulated_names()
    conn = _connect_readonly(str(db))
    try:
        where, params = [], []
        if trial_ids is not None:
            ids = [int(i) for i in trial_ids]
            if not ids:
                return []
            conn.execute("CREATE TEMP TABLE IF NOT EXISTS wanted (id INTEGER PRIMARY KEY)")
            conn.execute("DELETE FROM wanted")
            conn.executemany("INSERT OR IGNORE INTO wanted VALUES (?)", [(i,) for i in ids])
            where.append("t.id IN (SELECT id FROM wanted)")
        if status is not None:
            where.append("t.status = ?")
            params.append(status)
        clause = " AND ".join(where) or "1"
        trials = conn.execute(
            f"SELECT id, layout, mode, human, participant, seed, status, score, soups, "
            f"ticks_done, settings_json FROM trials t WHERE {clause} ORDER BY id",
            params).fetchall()
        if not trials:
            return []
        chosen = f"(SELECT id FROM trials t WHERE {clause})"
        counts: dict[tuple[int, str], int] = {
            (r[0], r[1]): r[2] for r in conn.execute(
                f"SELECT trial_id, sender, count(*) FROM messages WHERE trial_id IN {chosen} "
                "GROUP BY trial_id, sender", params)}
        fallbacks = dict(conn.execute(
            f"SELECT trial_id, sum(fallback) FROM backend_calls WHERE trial_id IN {chosen} "
            "GROUP BY trial_id", params).fetchall())
        answers: dict[tuple[int, str], Any] = {}
        for r in conn.execute(
                f"SELECT trial_id, question_id, answer FROM survey_answers WHERE trial_id IN "
                f"{chosen} AND question_id LIKE 'metric:%' ORDER BY id", params):
            answers[(r[0], r[1])] = r[2]
        switches: dict[int, list[tuple[int, str, str]]] = {}
        for r in conn.execute(
                f"SELECT trial_id, tick, from_mode, to_mode FROM mode_switches WHERE trial_id "
                f"IN {chosen} ORDER BY trial_id, tick, id", params):
            switches.setdefault(r[0], []).append((r[1], r[2], r[3]))
    finally:
        conn.close()
    out = []
    for t in trials:
        tid = t["id"]
        settings = json.loads(t["settings_json"] or "{}")
        reading = answers.get((tid, READING_TICKS))
        ticks = int(t["ticks_done"])
        segments = _timeline(ticks, t["mode"], answers.get((tid, INITIAL_MODE)),
                             switches.get(tid, []))
        share: dict[str, float] = {}
        for start, end, mode in segments:
            share[mode] = share.get(mode, 0.0) + (end - start) / ticks
        soups = t["soups"]
        out.append(TrialMetrics(
            id=tid, layout=t["layout"], mode=t["mode"], human=t["human"],
            participant=t["participant"], seed=t["seed"], status=t["status"],
            score=int(t["score"]), soups=int(soups) if soups is not None else 0, ticks=ticks,
            robot_messages=counts.get((tid, "robot"), 0),
            human_messages=counts.get((tid, "human"), 0),
            fallbacks=int(fallbacks.get(tid) or 0),
            reading_ticks=reading if isinstance(reading, int | float) else None,
            simulated="eval" in (settings.get("extra") or {}) or t["human"] in simulated,
            mode_share={m: round(v, 4) for m, v in share.items()},
            timeline=segments, switches=len(switches.get(tid, [])),
            tick_seconds=(settings.get("extra") or {}).get("tick_seconds")))
    return out


def mode_rank(mode: str) -> tuple[int, str]:
    """Sort key: HRT-ML's order first, then any other mode by name."""
    return (MODE_ORDER.index(mode), "") if mode in MODE_ORDER else (len(MODE_ORDER), mode)


def layout_rank(layout: str) -> tuple[int, str]:
    order = ("tutorial",) + DEFAULT_LAYOUTS
    return (order.index(layout), "") if layout in order else (len(order), layout)


def _mean(values: Sequence[float]) -> float | None:
    return round(statistics.fmean(values), 3) if values else None


def _sd(values: Sequence[float]) -> float | None:
    return round(statistics.stdev(values), 3) if len(values) > 1 else (0.0 if values else None)


def summarize(metrics: Sequence[TrialMetrics]) -> list[dict[str, Any]]:
    """One row per (layout, mode, human): means and SDs, in layout then mode order."""
    groups: dict[tuple[str, str, str], list[TrialMetrics]] = {}
    for m in metrics:
        groups.setdefault((m.layout, m.mode, m.human), []).append(m)
    rows = []
    for (layout, mode, human), group in sorted(
            groups.items(), key=lambda kv: (layout_rank(kv[0][0]), mode_rank(kv[0][1]),
                                            kv[0][2])):
        scores = [float(m.score) for m in group]
        reading = [m.reading_ticks for m in group if m.reading_ticks is not None]
        share: dict[str, float] = {}
        for m in group:
            for sub, value in m.mode_share.items():
                share[sub] = share.get(sub, 0.0) + value / len(group)
        rows.append({
            "layout": layout, "mode": mode, "human": human, "trials": len(group),
            "score_mean": _mean(scores), "score_sd": _sd(scores),
            "soups_mean": _mean([float(m.soups) for m in group]),
            "robot_messages_mean": _mean([float(m.robot_messages) for m in group]),
            "reading_ticks_mean": _mean(reading),
            "fallbacks_mean": _mean([float(m.fallbacks) for m in group]),
            "mode_share": {k: round(v, 3) for k, v in sorted(share.items(),
                                                             key=lambda kv: mode_rank(kv[0]))},
        })
    return rows


def fmt(value: float | None, digits: int = 1) -> str:
    """A table cell: a rounded number, or a dash for no data."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}f}"
