"""Aggregate reads of a whole store: the per-trial figures evaluation and report use.

These read through their own read-only connection (`connect_readonly`), one
aggregate query per table, so a store of thousands of trials reads in a
blink and nothing here can change the file. `hrtml_core.evaluation.metrics`
turns the figures into `TrialMetrics` (timelines, mode shares) and means.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.store.rows import MetricValue
from hrtml_core.store.schema import StoreError, check_readable, identify

READ_TIMEOUT = 120.0
"""Seconds a reader waits for a busy file (WAL readers wait only on a migration)."""

SIMULATED_HUMANS = frozenset({"scripted", "greedy", "follower", "sim"})
"""Human names known to be simulated, besides every registered `human_model`."""


def simulated_names(pm: HrtmlPluginManager) -> frozenset[str]:
    """The human names that mean a simulated partner: built-in ones and registered models."""
    try:
        return SIMULATED_HUMANS | frozenset(pm.registry("human_model").names())
    except HrtmlError:
        return SIMULATED_HUMANS


def connect_readonly(db: str | Path, timeout: float = READ_TIMEOUT) -> sqlite3.Connection:
    """A read-only connection for the aggregate queries (after `check_store` checked the file)."""
    uri = Path(db).resolve().as_uri() + "?mode=ro"
    conn = sqlite3.connect(uri, uri=True, timeout=timeout)
    conn.row_factory = sqlite3.Row
    return conn


def damaged(db: str | Path, error: sqlite3.Error) -> StoreError:
    """The one line for a store SQLite cannot read (a corrupted page, a truncated file)."""
    return StoreError(f"cannot read the store {db}: {error} (a damaged file? "
                      f"`sqlite3 {db} .recover` may save its rows)")


def check_store(db: str | Path) -> str:
    """Check that `db` is an hrtml store a reader can read as it is; return its path.

    Reads only: an empty file, a foreign one, an older schema (named with the command
    that upgrades it) or a newer one is one clear error, and the file is left as it was.
    """
    path = Path(db)
    if not path.exists():
        raise StoreError(f"no store at {path}: the file does not exist")
    if path.is_dir():
        raise StoreError(f"{path} is a directory, not a store file")
    try:
        conn = connect_readonly(path)
        try:
            check_readable(identify(conn, str(path)), str(path))
        finally:
            conn.close()
    except sqlite3.DatabaseError as error:
        if "not a database" in str(error):
            raise StoreError(f"{path} is not an SQLite database (nor an hrtml store)") from None
        raise damaged(path, error) from None
    return str(path)


@dataclass
class TrialCounts:
    """A trial's settings, result and counts: the fields `TrialFigures` and `TrialMetrics` share."""

    id: int
    layout: str
    mode: str
    human: str
    participant: str | None
    seed: int
    status: str
    score: int
    soups: int
    """0 where the trial has none recorded (a crashed trial)."""
    ticks: int
    robot_messages: int
    human_messages: int
    fallbacks: int


@dataclass
class TrialFigures(TrialCounts):
    """One trial as the aggregate queries see it: its counts and recorded metrics."""

    simulated: bool
    """`hrtml eval` wrote it (`extra.eval`), or its human is a simulated model's name."""
    settings_key: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    """`TrialInfo.extra` as started."""
    metrics: dict[str, MetricValue] = field(default_factory=dict)
    """The `trial_metrics` rows, by name."""
    switches: list[tuple[int, str, str]] = field(default_factory=list)
    """(tick, from mode, to mode) of each mode switch, in order."""


def trial_figures(db: str | Path, trial_ids: Sequence[int] | None = None,
                  status: str | None = "finished",
                  simulated: frozenset[str] | None = None) -> list[TrialFigures]:
    """Figures of the given trials (None: every trial with `status`), in id order.

    Robot and human messages are `messages` rows by sender, fallbacks
    `backend_calls` rows marked fallback, metrics the `trial_metrics` rows.
    A trial is simulated if `hrtml eval` wrote it or its human is one of
    `simulated` (default: the built-in simulated names); else it is from people. The
    file is only read (`check_store`). Without `trial_ids`, an evaluation's trial that
    is in the store twice (two runs before trials were claimed) counts once: the latest.
    """
    simulated = simulated if simulated is not None else SIMULATED_HUMANS
    check_store(db)
    try:
        conn = connect_readonly(db)
        try:
            figures = _figures(conn, trial_ids, status, simulated)
        finally:
            conn.close()
    except sqlite3.DatabaseError as error:
        raise damaged(db, error) from None
    return figures if trial_ids is not None else _once_each(figures)


def _once_each(figures: list[TrialFigures]) -> list[TrialFigures]:
    """The latest of each evaluation trial's settings (and participant parameters)."""
    latest: dict[str, int] = {}
    for f in figures:
        if "eval" in f.extra:
            latest[f.settings_key + json.dumps(f.extra["eval"].get("params"),
                                               sort_keys=True)] = f.id
    keep = set(latest.values())
    return [f for f in figures if "eval" not in f.extra or f.id in keep]


def _figures(conn: sqlite3.Connection, trial_ids: Sequence[int] | None, status: str | None,
             simulated: frozenset[str]) -> list[TrialFigures]:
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
        f"ticks_done, settings_json, settings_key FROM trials t WHERE {clause} ORDER BY id",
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
    metrics: dict[int, dict[str, MetricValue]] = {}
    for r in conn.execute(
            f"SELECT trial_id, name, value FROM trial_metrics WHERE trial_id IN {chosen}",
            params):
        metrics.setdefault(r[0], {})[r[1]] = r[2]
    switches: dict[int, list[tuple[int, str, str]]] = {}
    for r in conn.execute(
            f"SELECT trial_id, tick, from_mode, to_mode FROM mode_switches WHERE trial_id "
            f"IN {chosen} ORDER BY trial_id, tick, id", params):
        switches.setdefault(r[0], []).append((r[1], r[2], r[3]))
    out = []
    for t in trials:
        tid = t["id"]
        extra = json.loads(t["settings_json"] or "{}").get("extra") or {}
        soups = t["soups"]
        out.append(TrialFigures(
            id=tid, layout=t["layout"], mode=t["mode"], human=t["human"],
            participant=t["participant"], seed=t["seed"], status=t["status"],
            score=int(t["score"]), soups=int(soups) if soups is not None else 0,
            ticks=int(t["ticks_done"]), robot_messages=counts.get((tid, "robot"), 0),
            human_messages=counts.get((tid, "human"), 0),
            fallbacks=int(fallbacks.get(tid) or 0),
            simulated="eval" in extra or t["human"] in simulated, extra=extra,
            settings_key=t["settings_key"],
            metrics=metrics.get(tid, {}), switches=switches.get(tid, [])))
    return out
