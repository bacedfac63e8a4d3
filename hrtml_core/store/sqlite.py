"""The SQLite store every trial writes into as it runs (see docs/store.md).

One file in WAL mode holds trials, their ticks and everything that happened
in each tick (kitchen events, messages, assignments, graph revisions, backend
calls, feedback-mode switches), per-trial metrics and survey answers.
`Store.record_tick` writes one tick and all of its records in one
transaction, so with the default `commit_every=1` a crash of the process
loses at most the tick being written.

Threads: a `Store` owns one `sqlite3` connection and must be used from the
thread that created it (sqlite3 enforces this). Other threads or processes
that want to read while a trial runs open their own `Store` (WAL lets readers
and one writer work side by side).

The schema is built by `schema.MIGRATIONS` when a file is opened.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Self

from hrtml_core.framework.records import TickRecord, TrialInfo, dumps
from hrtml_core.store.reads import StoreReads
from hrtml_core.store.rows import (
    MetricValue,
    TrialRow,
)
from hrtml_core.store.schema import StoreError, check_readable, identify, migrate
from hrtml_core.store.texts import (
    CallStorage,
    TextWriter,
    call_columns,
    check_storage,
    compact_rows,
)
from hrtml_core.store.writers import writer_alive, writer_id


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


# -- SQL -----------------------------------------------------------------------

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
                 "tokens_out, outcome, fallback, attempts, error, request_json, response_json, "
                 "request_ref, response_ref) "
                 "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
_INSERT_SWITCHES = ("INSERT INTO mode_switches (trial_id, tick, from_mode, to_mode, reason_json) "
                    "VALUES (?, ?, ?, ?, ?)")


def _check_value(what: str, value: object) -> None:
    if value is not None and not isinstance(value, int | float | str):
        raise StoreError(f"{what} is a number or text, not {type(value).__name__}")


# -- the store -------------------------------------------------------------------


END_STATUSES = ("finished", "aborted", "crashed", "abandoned")


class Store(StoreReads):
    """One SQLite file of trials; open it, write trials as they run, read them back.

    `commit_every` is how many ticks `record_tick` groups into one commit. The
    default, 1, is the crash guarantee: a killed process loses at most the
    tick being written. Evaluation may raise it (say 50) for speed and lose
    up to that many ticks on a crash; every other write, `flush()` and
    `close()` commit what is pending.

    `calls` is how backend calls' texts are kept (store/texts.py): ``compact`` (rules
    answers by reference, model calls' texts deduplicated and compressed) or ``full``
    (everything inline, for debugging).

    Use a Store from the thread that opened it (one connection, checked by
    sqlite3): the game loop owns it, and code running beside the loop hands
    its records to the loop for the next `TickRecord`. Missing parent
    directories are created.
    """

    def __init__(self, path: str | Path, *, commit_every: int = 1,
                 timeout: float = 10.0, readonly: bool = False,
                 calls: CallStorage = "compact") -> None:
        if commit_every < 1:
            raise StoreError(f"commit_every must be at least 1, not {commit_every}")
        self.calls = check_storage(calls)
        self._texts = TextWriter()
        self.path = str(path)
        self.commit_every = commit_every
        self.readonly = readonly
        self._pending = 0
        self._writer = writer_id()
        if readonly:
            if not Path(self.path).is_file():
                raise StoreError(f"no store at {self.path}: the file does not exist")
        elif self.path != ":memory:":
            try:
                Path(self.path).parent.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise StoreError(f"cannot open store {self.path}: {error}") from None
        try:
            # isolation_level=None: transactions are ours (BEGIN/COMMIT below), never implicit.
            if readonly:
                self._conn = sqlite3.connect(Path(self.path).resolve().as_uri() + "?mode=ro",
                                             uri=True, isolation_level=None, timeout=timeout)
            else:
                self._conn = sqlite3.connect(self.path, isolation_level=None, timeout=timeout)
        except sqlite3.Error as error:
            raise StoreError(f"cannot open store {self.path}: {error}") from None
        try:
            # Identify the file before anything changes it: a foreign file stays as it was.
            version = identify(self._conn, self.path)
            if readonly:
                check_readable(version, self.path)
                self.schema_version = version
                self.journal_mode = self._conn.execute("PRAGMA journal_mode").fetchone()[0]
                return
            self.journal_mode = self._conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            self._conn.execute("PRAGMA synchronous = NORMAL")
            self._conn.execute("PRAGMA foreign_keys = ON")
            self._migrate()
        except sqlite3.DatabaseError as error:
            self._conn.close()
            if "not a database" in str(error):
                raise StoreError(f"{self.path} is not an SQLite database "
                                 "(nor an hrtml store)") from None
            raise StoreError(f"cannot open store {self.path}: {error}") from None
        except BaseException:
            self._conn.close()
            raise

    # -- opening and schema

    def _migrate(self) -> None:
        self.schema_version = migrate(self._conn, self.path)

    def close(self) -> None:
        """Commit what is pending and close; closing twice is harmless."""
        conn = getattr(self, "_conn", None)
        if conn is None:
            return
        try:
            if not self.readonly:
                self.flush()
                try:
                    conn.execute("PRAGMA optimize")  # refreshes query statistics; optional
                except sqlite3.OperationalError:
                    pass
        finally:
            conn.close()
            self._conn = None  # type: ignore[assignment]

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()  # ticks written so far are whole (each is atomic): keep them

    def __repr__(self) -> str:
        return f"Store({self.path!r}, commit_every={self.commit_every})"

    # -- writing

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
            return self._insert_trial(conn, info)

    def _insert_trial(self, conn: sqlite3.Connection, info: TrialInfo) -> int:
        cursor = conn.execute(
            "INSERT INTO trials (created_at, layout, mode, backend, planner, human, seed, "
            "participant, settings_json, settings_key, ticks_planned, writer) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (_now(), info.layout, info.mode, info.backend, info.planner, info.human,
             info.seed, info.participant, dumps(info.model_dump(mode="json")),
             info.settings_key, info.ticks_planned, self._writer))
        return int(cursor.lastrowid)  # type: ignore[arg-type]

    def claim_trial(self, info: TrialInfo, done: Callable[[TrialRow], bool] | None = None
                    ) -> tuple[int | None, int | None]:
        """Start a trial unless its settings are finished or running elsewhere, atomically.

        Returns (new trial id, None), or (None, id of the trial that holds the
        settings: finished, or running in a live process). `done(row)` says
        whether a finished trial with the key counts (default: any). A running
        trial whose writer is gone is marked 'abandoned' and its claim taken
        over. Two processes claiming one key: the write lock (BEGIN IMMEDIATE)
        and the claims table's primary key let exactly one of them start it.
        """
        key = info.settings_key
        with self._transaction() as conn:
            for row in self._rows("SELECT * FROM trials WHERE settings_key = ? AND "
                                  "status = 'finished' ORDER BY id DESC", (key,)):
                finished = TrialRow.model_validate(row)
                if done is None or done(finished):
                    return None, finished.id
            held = conn.execute(
                "SELECT c.trial_id, t.status, t.writer FROM trial_claims c JOIN trials t "
                "ON t.id = c.trial_id WHERE c.settings_key = ?", (key,)).fetchone()
            if held is not None and held[1] == "running":
                if writer_alive(held[2]) and held[2] != self._writer:
                    return None, int(held[0])
                conn.execute("UPDATE trials SET status = 'abandoned', ended_at = ? "
                             "WHERE id = ?", (_now(), held[0]))
            conn.execute("DELETE FROM trial_claims WHERE settings_key = ?", (key,))
            trial_id = self._insert_trial(conn, info)
            conn.execute("INSERT INTO trial_claims (settings_key, trial_id, writer, claimed_at) "
                         "VALUES (?, ?, ?, ?)", (key, trial_id, self._writer, _now()))
        return trial_id, None

    def compact_calls(self) -> int:
        """Keep the calls stored inline (an older store, or one written ``full``) the compact
        way, then give the space back to the file (VACUUM); returns the rows rewritten."""
        with self._transaction() as conn:
            try:
                changed = compact_rows(conn, self._texts)
            except BaseException:
                self._texts.forget()
                raise
        if changed:
            self._conn.execute("VACUUM")
        return changed

    def set_trial_info(self, trial_id: int, info: TrialInfo) -> None:
        """Replace a running trial's settings (a trial claimed before it was played
        elsewhere gets the info its Session started with); its claim follows the key."""
        with self._transaction() as conn:
            cursor = conn.execute(
                "UPDATE trials SET layout = ?, mode = ?, backend = ?, planner = ?, human = ?, "
                "seed = ?, participant = ?, settings_json = ?, settings_key = ?, "
                "ticks_planned = ? WHERE id = ? AND status = 'running'",
                (info.layout, info.mode, info.backend, info.planner, info.human, info.seed,
                 info.participant, dumps(info.model_dump(mode="json")), info.settings_key,
                 info.ticks_planned, trial_id))
            if cursor.rowcount != 1:
                raise StoreError(self._not_running(trial_id, "cannot set its settings"))
            conn.execute("UPDATE OR REPLACE trial_claims SET settings_key = ? "
                         "WHERE trial_id = ?", (info.settings_key, trial_id))

    def mark_abandoned(self, settings_keys: Iterable[str]) -> list[int]:
        """Mark 'abandoned' the running trials of these settings whose writer is gone."""
        keys = list(settings_keys)
        with self._transaction() as conn:
            conn.execute("CREATE TEMP TABLE IF NOT EXISTS keys_wanted (k TEXT PRIMARY KEY)")
            conn.execute("DELETE FROM keys_wanted")
            conn.executemany("INSERT OR IGNORE INTO keys_wanted VALUES (?)", [(k,) for k in keys])
            running = conn.execute(
                "SELECT id, writer FROM trials WHERE status = 'running' AND settings_key IN "
                "(SELECT k FROM keys_wanted)").fetchall()
            gone = [trial_id for trial_id, writer in running if not writer_alive(writer)]
            conn.executemany("UPDATE trials SET status = 'abandoned', ended_at = ? WHERE id = ?",
                             [(_now(), trial_id) for trial_id in gone])
        return gone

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
                                  *call_columns(c.backend, dumps(c.request), dumps(c.response),
                                                self.calls))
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
                    if sql is _INSERT_CALLS:
                        params = [self._with_refs(conn, p) for p in params]
                    conn.executemany(sql, params)
        except BaseException as error:
            self._texts.forget()  # texts inserted in the undone tick are gone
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

    def _with_refs(self, conn: sqlite3.Connection, params: tuple) -> tuple:
        """A call row's parameters with its texts to reference replaced by their ids."""
        *head, request, response = params
        return (*head, None if request is None else self._texts.ref(conn, request),
                None if response is None else self._texts.ref(conn, response))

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
