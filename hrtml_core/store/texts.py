"""Backend calls' request and response text, kept small: deduplicated and zlib-compressed.

A 240-trial evaluation with the model-free rules backend made ~21,000 calls, and storing
each call's whole request (the kitchen's structured context) and response inline took
80 MB of a 99 MB store. Schema version 6 keeps the texts in `call_texts`, one row per
distinct text (found by its digest), compressed; `backend_calls.request_ref` and
`response_ref` point at them. What a call keeps depends on `CallStorage`:

- ``compact`` (the default): a call the rules backend answered keeps its kind, outcome,
  latency and a reference to its answer (which the replay backend needs); its request is
  dropped (rules answer from the game state, which the tick rows keep). Model calls keep
  request and response, by reference.
- ``full``: every call's request and response inline in `request_json`/`response_json`,
  as before version 6 (for debugging the rules backend).

Reading resolves references back to JSON text, so `Store.backend_calls()` returns the same
rows whatever way they were written.
"""

from __future__ import annotations

import sqlite3
import zlib
from collections.abc import Iterable, Sequence
from hashlib import sha256
from typing import Any, Literal

CallStorage = Literal["compact", "full"]
CALL_STORAGE: tuple[str, ...] = ("compact", "full")
RULES_BACKENDS = frozenset({"rules"})
"""Backends (as a call row names who answered) whose requests compact storage drops."""
NO_TEXT = "null"
"""What a JSON column holds for no value (dumps(None)): kept inline, never referenced."""
_CHUNK = 900
"""Ids per `IN (...)` (SQLite's default limit on parameters is 999)."""


def check_storage(value: str) -> CallStorage:
    from hrtml_core.store.schema import StoreError

    if value not in CALL_STORAGE:
        raise StoreError(f"calls are stored {' or '.join(CALL_STORAGE)}, not {value!r}")
    return value  # type: ignore[return-value]


def digest(text: str) -> bytes:
    return sha256(text.encode("utf-8")).digest()[:16]


class TextWriter:
    """Puts texts into `call_texts` once each and hands back their ids (per connection).

    The digest -> id cache is safe across processes: rows are never changed or deleted,
    and a text another process inserted first is found by `INSERT OR IGNORE` + `SELECT`.
    """

    def __init__(self) -> None:
        self._ids: dict[bytes, int] = {}

    def ref(self, conn: sqlite3.Connection, text: str) -> int:
        key = digest(text)
        known = self._ids.get(key)
        if known is not None:
            return known
        data = text.encode("utf-8")
        conn.execute("INSERT OR IGNORE INTO call_texts (digest, size, body) VALUES (?, ?, ?)",
                     (key, len(data), zlib.compress(data, 6)))
        text_id = int(conn.execute("SELECT id FROM call_texts WHERE digest = ?",
                                   (key,)).fetchone()[0])
        self._ids[key] = text_id
        return text_id

    def forget(self) -> None:
        """Drop the cache (after a rollback the ids it learnt may not exist)."""
        self._ids.clear()


def call_columns(backend: str, request: str, response: str, storage: CallStorage
                 ) -> tuple[str, str, Any, Any]:
    """(request_json, response_json, request text to reference, response text to reference).

    The texts to reference are None when the column keeps its text inline (or nothing).
    """
    if storage == "full":
        return request, response, None, None
    request_text = None if backend in RULES_BACKENDS or request == NO_TEXT else request
    response_text = None if response == NO_TEXT else response
    return NO_TEXT, response if response_text is None else NO_TEXT, request_text, response_text


def resolve(conn: sqlite3.Connection, rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows of `backend_calls` with their referenced texts put back in the `*_json` columns.

    Rows of a store before version 6 have no `*_ref` columns and come back as they are.
    """
    if not rows or "request_ref" not in rows[0]:
        return list(rows)
    wanted = {r[name] for r in rows for name in ("request_ref", "response_ref")
              if r[name] is not None}
    texts = read_texts(conn, wanted)
    out = []
    for row in rows:
        row = dict(row)
        for name in ("request", "response"):
            ref = row.pop(f"{name}_ref")
            if ref is not None:
                row[f"{name}_json"] = texts[ref]
        out.append(row)
    return out


def read_texts(conn: sqlite3.Connection, ids: Iterable[int]) -> dict[int, str]:
    wanted = sorted(ids)
    texts: dict[int, str] = {}
    for start in range(0, len(wanted), _CHUNK):
        chunk = wanted[start:start + _CHUNK]
        marks = ",".join("?" * len(chunk))
        for text_id, body in conn.execute(
                f"SELECT id, body FROM call_texts WHERE id IN ({marks})", chunk):
            texts[int(text_id)] = zlib.decompress(body).decode("utf-8")
    return texts


def compact_rows(conn: sqlite3.Connection, writer: TextWriter) -> int:
    """Rewrite the calls a store kept inline (before version 6, or written ``full``) in
    compact form; returns how many rows changed. Run inside a transaction."""
    rows = conn.execute(
        "SELECT id, backend, request_json, response_json FROM backend_calls WHERE "
        "request_ref IS NULL AND response_ref IS NULL AND "
        "(request_json != ? OR response_json != ?)", (NO_TEXT, NO_TEXT)).fetchall()
    for call_id, backend, request, response in rows:
        request_json, response_json, request_text, response_text = call_columns(
            backend, request or NO_TEXT, response or NO_TEXT, "compact")
        conn.execute(
            "UPDATE backend_calls SET request_json = ?, response_json = ?, request_ref = ?, "
            "response_ref = ? WHERE id = ?",
            (request_json, response_json,
             None if request_text is None else writer.ref(conn, request_text),
             None if response_text is None else writer.ref(conn, response_text), call_id))
    return len(rows)
