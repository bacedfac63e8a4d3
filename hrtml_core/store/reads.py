"""Reading a store back: trials, ticks and the records of each tick (the `Store`'s reads).

A mixin of `Store` (store/sqlite.py), which owns the connection `_conn` and `path`.
"""

from __future__ import annotations

import sqlite3
from typing import Any

from hrtml_core.store.rows import (
    At,
    MetricValue,
    StoredAssignment,
    StoredCall,
    StoredEvent,
    StoredMessage,
    StoredModeSwitch,
    StoredRevision,
    SurveyAnswer,
    TickRow,
    TrialRow,
)
from hrtml_core.store.schema import StoreError
from hrtml_core.store.texts import resolve

_TRIAL_FILTERS = frozenset({"layout", "mode", "backend", "planner", "human", "seed",
                            "participant", "status", "settings_key"})


class StoreReads:
    """The read methods of `Store`."""

    _conn: sqlite3.Connection
    path: str

    def metrics(self, trial_id: int) -> dict[str, MetricValue]:
        """The trial's metrics by name (`record_metrics`), in name order."""
        return dict(self._conn.execute(
            "SELECT name, value FROM trial_metrics WHERE trial_id = ? ORDER BY name",
            (trial_id,)).fetchall())

    def _rows(self, sql: str, params: tuple[Any, ...] = ()) -> list[dict[str, Any]]:
        cursor = self._conn.execute(sql, params)
        names = [column[0] for column in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor]

    def find_finished(self, settings_key: str) -> int | None:
        """The latest finished trial with these settings, so an evaluation can skip it."""
        row = self._conn.execute(
            "SELECT id FROM trials WHERE settings_key = ? AND status = 'finished' "
            "ORDER BY id DESC LIMIT 1", (settings_key,)).fetchone()
        return None if row is None else int(row[0])

    def trials(self, **filters: Any) -> list[TrialRow]:
        """Trials in id order, filtered by equality on layout, mode, status, seed, etc."""
        unknown = set(filters) - _TRIAL_FILTERS
        if unknown:
            raise StoreError(f"unknown trial filter {', '.join(sorted(unknown))}; "
                             f"known: {', '.join(sorted(_TRIAL_FILTERS))}")
        where = " AND ".join(f"{name} IS ?" for name in filters) or "1"
        return [TrialRow.model_validate(row) for row in self._rows(
            f"SELECT * FROM trials WHERE {where} ORDER BY id", tuple(filters.values()))]

    def trial(self, trial_id: int) -> TrialRow:
        rows = self._rows("SELECT * FROM trials WHERE id = ?", (trial_id,))
        if not rows:
            raise StoreError(f"no trial {trial_id} in {self.path}")
        return TrialRow.model_validate(rows[0])

    def ticks(self, trial_id: int) -> list[TickRow]:
        return [TickRow.model_validate(row) for row in self._rows(
            "SELECT * FROM ticks WHERE trial_id = ? ORDER BY tick", (trial_id,))]

    def _table_rows(self, table: str, trial_id: int | None) -> list[dict[str, Any]]:
        if trial_id is None:
            return self._rows(f"SELECT * FROM {table} ORDER BY trial_id, tick, id")
        return self._rows(f"SELECT * FROM {table} WHERE trial_id = ? ORDER BY tick, id",
                          (trial_id,))

    def _records(self, model: type[At], table: str, trial_id: int | None) -> list[Any]:
        return [model.model_validate(row) for row in self._table_rows(table, trial_id)]

    def events(self, trial_id: int) -> list[StoredEvent]:
        return self._records(StoredEvent, "events", trial_id)

    def messages(self, trial_id: int) -> list[StoredMessage]:
        return self._records(StoredMessage, "messages", trial_id)

    def assignments(self, trial_id: int) -> list[StoredAssignment]:
        return self._records(StoredAssignment, "assignments", trial_id)

    def revisions(self, trial_id: int) -> list[StoredRevision]:
        return self._records(StoredRevision, "graph_revisions", trial_id)

    def backend_calls(self, trial_id: int | None = None) -> list[StoredCall]:
        """Calls of one trial, or of every trial (for latency and fallback reports).

        Texts kept by reference (schema 6, store/texts.py) are read back in place."""
        rows = resolve(self._conn, self._table_rows("backend_calls", trial_id))
        return [StoredCall.model_validate(row) for row in rows]

    def mode_switches(self, trial_id: int) -> list[StoredModeSwitch]:
        return self._records(StoredModeSwitch, "mode_switches", trial_id)

    def survey_answers(self, participant: str | None = None,
                       trial_id: int | None = None) -> list[SurveyAnswer]:
        """Answers in the order given, optionally of one participant and/or one trial."""
        clauses, params = [], []
        if participant is not None:
            clauses.append("participant = ?")
            params.append(participant)
        if trial_id is not None:
            clauses.append("trial_id = ?")
            params.append(trial_id)
        where = " AND ".join(clauses) or "1"
        return [SurveyAnswer.model_validate(row) for row in self._rows(
            f"SELECT * FROM survey_answers WHERE {where} ORDER BY id", tuple(params))]
