"""Writing trials into the store: one tick and all its records per transaction.

`TrialWriter.record_tick` writes one tick and all of its records in one
transaction, so with the default `commit_every=1` a crash of the process
loses at most the tick being written. Each trial records the process that
writes it (`writer_id`), so a later process can tell trials a dead process
left 'running' (`mark_crashed_trials`) from trials still being played.
"""

from __future__ import annotations

import os
import socket
import sqlite3
import uuid
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from datetime import UTC, datetime

from hrtml_core.framework.records import TickRecord, TrialInfo, dumps
from hrtml_core.store.rows import MetricValue
from hrtml_core.store.schema import StoreError

_PROCESS_TOKEN = uuid.uuid4().hex[:12]
"""Tells this process from an earlier one that had the same pid (containers reuse pids)."""

END_STATUSES = ("finished", "aborted", "crashed", "abandoned")


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def writer_id() -> str:
    """This process as a trial's writer: host, pid and a token of this process."""
    return f"{socket.gethostname()}:{os.getpid()}:{_PROCESS_TOKEN}"


_INSERT_TICK = ("INSERT INTO ticks (trial_id, tick, robot_action, human_action, reward, score) "
                "VALUES (?, ?, ?, ?, ?, ?)")
_UPDATE_TRIAL = ("UPDATE trials SET ticks_done = ticks_done + 1, score = ? "
                 "WHERE id = ? AND status = 'running'")
_INSERT_EVENTS = ("INSERT INTO events (trial_id, tick, kind, chef, position, item, "
                  "ingredients_json, points) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
_INSERT_MESSAGES = ("INSERT INTO messages (trial_id, tick, sender, kind, text) "
                    "VALUES (?, ?, ?, ?, ?)")
_INSERT_ASSIGNMENTS = ("INSERT INTO assignments (trial_id, tick, chef, subtask_id, subtask_name, "
                       "instruction) VALUES (?, ?, ?, ?, ?, ?)")
_INSERT_REVISIONS = ("INSERT INTO graph_revisions (trial_id, tick, reason, query_type, graph_json, "
                     "changes_json) VALUES (?, ?, ?, ?, ?, ?)")
_INSERT_CALLS = ("INSERT INTO backend_calls (trial_id, tick, kind, backend, latency_ms, tokens_in, "
                 "tokens_out, outcome, fallback, attempts, error, request_json, response_json) "
                 "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
_INSERT_SWITCHES = ("INSERT INTO mode_switches (trial_id, tick, from_mode, to_mode, reason_json) "
                    "VALUES (?, ?, ?, ?, ?)")


def _check_value(what: str, value: object) -> None:
    if value is not None and not isinstance(value, int | float | str):
        raise StoreError(f"{what} is a number or text, not {type(value).__name__}")


def writer_alive(writer: str | None) -> bool:
    """Whether the process that started a trial may still be writing to it."""
    if not writer:
        return False
    try:
        host, pid_text, token = writer.rsplit(":", 2)
        pid = int(pid_text)
    except ValueError:
        return False
    if host != socket.gethostname():
        return False  # WAL needs shared memory: a writer on another host cannot use this file
    if pid == os.getpid():
        return token == _PROCESS_TOKEN
    if os.name == "nt":
        return True  # no cheap liveness probe (os.kill would terminate it): keep it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class TrialWriter:
    """The writing half of `Store`: trials, their ticks, metrics and survey answers.

    It uses the Store's connection (`_conn`, transactions are explicit) and
    its `commit_every`; `_pending` counts the ticks not yet committed.
    """

    path: str
    commit_every: int
    _conn: sqlite3.Connection
    _pending: int
    _writer: str

    def flush(self) -> None:
        """Commit the ticks that `commit_every` has held back."""
        if self._conn.in_transaction:
            self._conn.execute("COMMIT")
        self._pending = 0

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        self.flush()
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            yield self._conn
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise
        self._conn.execute("COMMIT")

    def start_trial(self, info: TrialInfo) -> int:
        """Record a new running trial and return its id."""
        with self._transaction() as conn:
            cursor = conn.execute(
                "INSERT INTO trials (created_at, layout, mode, backend, planner, human, seed, "
                "participant, settings_json, settings_key, ticks_planned, writer) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (_now(), info.layout, info.mode, info.backend, info.planner, info.human,
                 info.seed, info.participant, dumps(info.model_dump(mode="json")),
                 info.settings_key, info.ticks_planned, self._writer))
        return int(cursor.lastrowid)  # type: ignore[arg-type]

    def record_tick(self, trial_id: int, record: TickRecord) -> None:
        """Write one tick and all its records atomically; commit per `commit_every`.

        A tick that fails (a duplicate tick number, a trial not running) is
        undone entirely and raises StoreError; earlier pending ticks stay.
        """
        t = record.tick
        try:
            rows = (
                (_INSERT_EVENTS, [(trial_id, t, e.kind, e.chef, e.position, e.item,
                                   dumps(e.ingredients) if e.ingredients else "[]", e.points)
                                  for e in record.events]),
                (_INSERT_MESSAGES, [(trial_id, t, m.sender, m.kind, m.text)
                                    for m in record.messages]),
                (_INSERT_ASSIGNMENTS, [(trial_id, t, a.chef, a.subtask_id, a.subtask_name,
                                        a.instruction) for a in record.assignments]),
                (_INSERT_REVISIONS, [(trial_id, t, r.reason, r.query_type, dumps(r.graph),
                                      dumps(r.changes)) for r in record.revisions]),
                (_INSERT_CALLS, [(trial_id, t, c.kind, c.backend, c.latency_ms, c.tokens_in,
                                  c.tokens_out, c.outcome, int(c.fallback), c.attempts, c.error,
                                  dumps(c.request), dumps(c.response))
                                 for c in record.calls]),
                (_INSERT_SWITCHES, [(trial_id, t, s.from_mode, s.to_mode, dumps(s.reason))
                                    for s in record.mode_switches]),
            )
        except TypeError as error:  # before touching the database
            raise StoreError(f"tick {t} of trial {trial_id}: {error}") from None
        conn = self._conn
        alone = self._pending == 0  # the transaction will hold this tick only
        conn.execute("BEGIN" if alone else "SAVEPOINT tick")
        try:
            if conn.execute(_UPDATE_TRIAL, (record.score, trial_id)).rowcount != 1:
                raise StoreError(self._not_running(trial_id, f"cannot record tick {t}"))
            conn.execute(_INSERT_TICK, (trial_id, t, record.robot_action, record.human_action,
                                        record.reward, record.score))
            for sql, params in rows:
                if params:
                    conn.executemany(sql, params)
        except BaseException as error:
            if alone:
                conn.execute("ROLLBACK")
            else:
                conn.execute("ROLLBACK TO tick")
                conn.execute("RELEASE tick")
            if isinstance(error, sqlite3.IntegrityError):
                raise StoreError(f"cannot record tick {t} of trial {trial_id} in "
                                 f"{self.path}: {error}") from None
            raise
        if not alone:
            conn.execute("RELEASE tick")
        self._pending += 1
        if self._pending >= self.commit_every:
            conn.execute("COMMIT")
            self._pending = 0

    def finish_trial(self, trial_id: int, score: int, soups: int,
                     status: str = "finished") -> None:
        """Close a running trial with its final score (commits pending ticks too).

        finished: played to the end; aborted: stopped by an error the user must fix;
        crashed: a bug; abandoned: the person left (a browser tab closed).
        """
        if status not in END_STATUSES:
            raise StoreError(f"a trial ends as {', '.join(END_STATUSES)}, not {status!r}")
        with self._transaction() as conn:
            cursor = conn.execute(
                "UPDATE trials SET status = ?, score = ?, soups = ?, ended_at = ? "
                "WHERE id = ? AND status = 'running'", (status, score, soups, _now(), trial_id))
            if cursor.rowcount != 1:
                raise StoreError(self._not_running(trial_id, f"cannot mark it {status}"))

    def mark_crashed_trials(self) -> list[int]:
        """Mark 'crashed' the running trials whose writing process is gone; return their ids.

        Call it where a crash left trials behind (before an evaluation resumes,
        when the server starts), not while reading: trials of live processes,
        this one included, are left alone.
        """
        with self._transaction() as conn:
            running = conn.execute(
                "SELECT id, writer FROM trials WHERE status = 'running'").fetchall()
            dead = [trial_id for trial_id, writer in running if not writer_alive(writer)]
            conn.executemany("UPDATE trials SET status = 'crashed' WHERE id = ?",
                             [(trial_id,) for trial_id in dead])
        return dead

    def add_survey_answer(self, participant: str, question_id: str,
                          answer: MetricValue, trial_id: int | None = None) -> int:
        """Store one answer (trial_id None: about the whole session, not one trial)."""
        _check_value("a survey answer", answer)
        with self._transaction() as conn:
            try:
                cursor = conn.execute(
                    "INSERT INTO survey_answers (trial_id, participant, question_id, answer, "
                    "created_at) VALUES (?, ?, ?, ?, ?)",
                    (trial_id, participant, question_id, answer, _now()))
            except sqlite3.IntegrityError as error:
                raise StoreError(f"cannot store the answer to {question_id!r}: "
                                 f"{error} (is there a trial {trial_id}?)") from None
        return int(cursor.lastrowid)  # type: ignore[arg-type]

    def record_metrics(self, trial_id: int, metrics: Mapping[str, MetricValue]) -> None:
        """Set per-trial figures only the writer knows (say a human model's reading time).

        Any trial, running or not; a name set again keeps the new value.
        """
        for name, value in metrics.items():
            if not isinstance(name, str) or not name:
                raise StoreError(f"a metric name is non-empty text, not {name!r}")
            _check_value(f"metric {name!r}", value)
        with self._transaction() as conn:
            try:
                conn.executemany(
                    "INSERT OR REPLACE INTO trial_metrics (trial_id, name, value) "
                    "VALUES (?, ?, ?)", [(trial_id, k, v) for k, v in metrics.items()])
            except sqlite3.IntegrityError as error:
                raise StoreError(f"cannot store the metrics of trial {trial_id}: {error} "
                                 f"(no trial {trial_id} in {self.path}?)") from None

    def _not_running(self, trial_id: int, what: str) -> str:
        row = self._conn.execute("SELECT status FROM trials WHERE id = ?",
                                 (trial_id,)).fetchone()
        if row is None:
            return f"{what}: no trial {trial_id} in {self.path}"
        return f"{what}: trial {trial_id} is {row[0]}, not running"
