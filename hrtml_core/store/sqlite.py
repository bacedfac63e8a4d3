"""The SQLite store every trial writes into as it runs (see docs/store.md).

One file in WAL mode holds trials, their ticks and everything that happened
in each tick (kitchen events, messages, assignments, graph revisions, backend
calls, feedback-mode switches), per-trial metrics and survey answers.
`Store` opens the file and brings it to the current schema
(`schema.MIGRATIONS`); what it writes is in `writing.TrialWriter`, what it
reads back in `reading.TrialReader`.

Threads: a `Store` owns one `sqlite3` connection and must be used from the
thread that created it (sqlite3 enforces this). Other threads or processes
that want to read while a trial runs open their own `Store` (WAL lets readers
and one writer work side by side).
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from types import TracebackType
from typing import Self

from hrtml_core.store.reading import TrialReader
from hrtml_core.store.schema import StoreError, migrate
from hrtml_core.store.writing import END_STATUSES, TrialWriter, writer_id

__all__ = ["END_STATUSES", "Store"]


class Store(TrialWriter, TrialReader):
    """One SQLite file of trials; open it, write trials as they run, read them back.

    `commit_every` is how many ticks `record_tick` groups into one commit. The
    default, 1, is the crash guarantee: a killed process loses at most the
    tick being written. Evaluation may raise it (say 50) for speed and lose
    up to that many ticks on a crash; every other write, `flush()` and
    `close()` commit what is pending.

    Use a Store from the thread that opened it (one connection, checked by
    sqlite3): the game loop owns it, and code running beside the loop hands
    its records to the loop for the next `TickRecord`. Missing parent
    directories are created.
    """

    def __init__(self, path: str | Path, *, commit_every: int = 1,
                 timeout: float = 10.0) -> None:
        if commit_every < 1:
            raise StoreError(f"commit_every must be at least 1, not {commit_every}")
        self.path = str(path)
        self.commit_every = commit_every
        self._pending = 0
        self._writer = writer_id()
        if self.path != ":memory:":
            try:
                Path(self.path).parent.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise StoreError(f"cannot open store {self.path}: {error}") from None
        try:
            # isolation_level=None: transactions are ours (BEGIN/COMMIT in writing.py), never implicit.
            self._conn = sqlite3.connect(self.path, isolation_level=None, timeout=timeout)
        except sqlite3.Error as error:
            raise StoreError(f"cannot open store {self.path}: {error}") from None
        try:
            self.journal_mode: str = self._conn.execute(
                "PRAGMA journal_mode = WAL").fetchone()[0]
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
