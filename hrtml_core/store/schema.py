"""The store's schema: the migrations that build it, and opening a file at its version.

`MIGRATIONS` is applied in order and tracked with `PRAGMA user_version`:
opening an older file upgrades it, a newer one is refused. Never edit a
released migration; append a new one (see docs/store.md).
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator

from hrtml_core.errors import HrtmlError


class StoreError(HrtmlError):
    """A store file that cannot be used, or a write the store refuses (names the file)."""


APPLICATION_ID = 0x48525431
"""`PRAGMA application_id` of an hrtml store ("HRT1"), so a foreign SQLite file is recognised."""

MIGRATIONS: tuple[str, ...] = (
    # -- version 1: trials and what happens in their ticks ---------------------
    f"""
    PRAGMA application_id = {APPLICATION_ID};
    CREATE TABLE trials (
        id            INTEGER PRIMARY KEY,
        created_at    TEXT    NOT NULL,
        layout        TEXT    NOT NULL,
        mode          TEXT    NOT NULL,
        backend       TEXT    NOT NULL,
        planner       TEXT    NOT NULL,
        human         TEXT    NOT NULL,
        seed          INTEGER NOT NULL,
        participant   TEXT,
        settings_json TEXT    NOT NULL,
        settings_key  TEXT    NOT NULL,
        status        TEXT    NOT NULL DEFAULT 'running'
                      CHECK (status IN ('running', 'finished', 'crashed', 'aborted')),
        ticks_planned INTEGER NOT NULL,
        ticks_done    INTEGER NOT NULL DEFAULT 0,
        score         INTEGER NOT NULL DEFAULT 0,
        soups         INTEGER,
        ended_at      TEXT,
        writer        TEXT
    );
    CREATE INDEX trials_settings_key ON trials (settings_key);
    CREATE INDEX trials_status ON trials (status);

    CREATE TABLE ticks (
        trial_id     INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick         INTEGER NOT NULL,
        robot_action TEXT    NOT NULL,
        human_action TEXT    NOT NULL,
        reward       INTEGER NOT NULL,
        score        INTEGER NOT NULL,
        PRIMARY KEY (trial_id, tick)
    ) WITHOUT ROWID;

    CREATE TABLE events (
        id               INTEGER PRIMARY KEY,
        trial_id         INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick             INTEGER NOT NULL,
        kind             TEXT    NOT NULL,
        chef             INTEGER,
        position         INTEGER,
        item             TEXT,
        ingredients_json TEXT    NOT NULL DEFAULT '[]',
        points           INTEGER NOT NULL DEFAULT 0
    );
    CREATE INDEX events_trial ON events (trial_id, tick);

    CREATE TABLE messages (
        id       INTEGER PRIMARY KEY,
        trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick     INTEGER NOT NULL,
        sender   TEXT    NOT NULL,
        kind     TEXT    NOT NULL,
        text     TEXT    NOT NULL
    );
    CREATE INDEX messages_trial ON messages (trial_id, tick);

    CREATE TABLE assignments (
        id           INTEGER PRIMARY KEY,
        trial_id     INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick         INTEGER NOT NULL,
        chef         TEXT    NOT NULL,
        subtask_id   INTEGER,
        subtask_name TEXT,
        instruction  TEXT
    );
    CREATE INDEX assignments_trial ON assignments (trial_id, tick);

    CREATE TABLE graph_revisions (
        id           INTEGER PRIMARY KEY,
        trial_id     INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick         INTEGER NOT NULL,
        reason       TEXT    NOT NULL,
        query_type   TEXT,
        graph_json   TEXT    NOT NULL,
        changes_json TEXT    NOT NULL DEFAULT '[]'
    );
    CREATE INDEX graph_revisions_trial ON graph_revisions (trial_id, tick);

    CREATE TABLE backend_calls (
        id            INTEGER PRIMARY KEY,
        trial_id      INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick          INTEGER NOT NULL,
        kind          TEXT    NOT NULL,
        backend       TEXT    NOT NULL,
        latency_ms    REAL    NOT NULL,
        tokens_in     INTEGER,
        tokens_out    INTEGER,
        outcome       TEXT    NOT NULL,
        fallback      INTEGER NOT NULL DEFAULT 0 CHECK (fallback IN (0, 1)),
        attempts      INTEGER NOT NULL DEFAULT 1,
        error         TEXT,
        request_json  TEXT    NOT NULL DEFAULT 'null',
        response_json TEXT    NOT NULL DEFAULT 'null'
    );
    CREATE INDEX backend_calls_trial ON backend_calls (trial_id, tick);

    CREATE TABLE mode_switches (
        id          INTEGER PRIMARY KEY,
        trial_id    INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        tick        INTEGER NOT NULL,
        from_mode   TEXT    NOT NULL,
        to_mode     TEXT    NOT NULL,
        reason_json TEXT    NOT NULL DEFAULT 'null'
    );
    CREATE INDEX mode_switches_trial ON mode_switches (trial_id, tick);
    """,
    # -- version 2: survey answers (a trial's, or a participant's overall) ------
    """
    CREATE TABLE survey_answers (
        id          INTEGER PRIMARY KEY,
        trial_id    INTEGER REFERENCES trials (id) ON DELETE CASCADE,
        participant TEXT NOT NULL,
        question_id TEXT NOT NULL,
        answer,
        created_at  TEXT NOT NULL
    );
    CREATE INDEX survey_answers_trial ON survey_answers (trial_id);
    CREATE INDEX survey_answers_participant ON survey_answers (participant);
    """,
    # -- version 3: per-trial metrics (before: survey answers named 'metric:...') ----
    """
    CREATE TABLE trial_metrics (
        trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        name     TEXT    NOT NULL,
        value,
        PRIMARY KEY (trial_id, name)
    ) WITHOUT ROWID;
    INSERT OR REPLACE INTO trial_metrics (trial_id, name, value)
        SELECT trial_id, substr(question_id, 8), answer FROM survey_answers
        WHERE trial_id IS NOT NULL AND substr(question_id, 1, 7) = 'metric:'
        ORDER BY id;
    DELETE FROM survey_answers
        WHERE trial_id IS NOT NULL AND substr(question_id, 1, 7) = 'metric:';
    """,
    # -- version 4: a trial whose person left (a browser tab closed) is 'abandoned' -----
    # SQLite cannot change a CHECK constraint in place: the table is rebuilt (foreign
    # keys are off while migrations run, so the rows that point at trials stay).
    """
    CREATE TABLE trials_v4 (
        id            INTEGER PRIMARY KEY,
        created_at    TEXT    NOT NULL,
        layout        TEXT    NOT NULL,
        mode          TEXT    NOT NULL,
        backend       TEXT    NOT NULL,
        planner       TEXT    NOT NULL,
        human         TEXT    NOT NULL,
        seed          INTEGER NOT NULL,
        participant   TEXT,
        settings_json TEXT    NOT NULL,
        settings_key  TEXT    NOT NULL,
        status        TEXT    NOT NULL DEFAULT 'running'
                      CHECK (status IN ('running', 'finished', 'crashed', 'aborted',
                                         'abandoned')),
        ticks_planned INTEGER NOT NULL,
        ticks_done    INTEGER NOT NULL DEFAULT 0,
        score         INTEGER NOT NULL DEFAULT 0,
        soups         INTEGER,
        ended_at      TEXT,
        writer        TEXT
    );
    INSERT INTO trials_v4 SELECT * FROM trials;
    DROP TABLE trials;
    ALTER TABLE trials_v4 RENAME TO trials;
    CREATE INDEX trials_settings_key ON trials (settings_key);
    CREATE INDEX trials_status ON trials (status);
    """,
    # -- version 5: an evaluation claims a trial's settings before it runs them ------------
    # One row per settings key: the trial that holds the claim and its writer. Two runs of
    # one plan on one store both try to insert it; the primary key lets one of them win.
    """
    CREATE TABLE trial_claims (
        settings_key TEXT    PRIMARY KEY,
        trial_id     INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        writer       TEXT    NOT NULL,
        claimed_at   TEXT    NOT NULL
    ) WITHOUT ROWID;
    """,
    # -- version 6: backend calls' texts deduplicated and compressed (store/texts.py) ------
    # Rows written before keep their text inline in request_json/response_json; new rows
    # point at call_texts (NULL: the text is inline, or was not kept).
    """
    CREATE TABLE call_texts (
        id     INTEGER PRIMARY KEY,
        digest BLOB    NOT NULL UNIQUE,
        size   INTEGER NOT NULL,
        body   BLOB    NOT NULL
    );
    ALTER TABLE backend_calls ADD COLUMN request_ref INTEGER REFERENCES call_texts (id);
    ALTER TABLE backend_calls ADD COLUMN response_ref INTEGER REFERENCES call_texts (id);
    """,
)
"""Schema scripts; the database's `user_version` is how many of them it has had."""

SCHEMA_VERSION = len(MIGRATIONS)
READABLE_FROM = 4
"""The oldest schema reading commands read as it is (versions 4 and 5 differ only in a
table readers do not use; version 6's call references are resolved when present); an older
file must be upgraded (`hrtml store upgrade`) first."""


def statements(script: str) -> Iterator[str]:
    """Split a migration script into statements (sqlite3 runs one per execute)."""
    buffer = ""
    for piece in script.split(";"):
        buffer += piece + ";"
        if sqlite3.complete_statement(buffer):
            if buffer.strip(" \n\t;"):
                yield buffer
            buffer = ""
    if buffer.strip(" \n\t;"):
        yield buffer


def version_of(conn: sqlite3.Connection) -> int:
    return int(conn.execute("PRAGMA user_version").fetchone()[0])


def identify(conn: sqlite3.Connection, path: str) -> int:
    """The store schema version of the file on `conn`, reading only (0: an empty file).

    Refuses a foreign SQLite file, one that has tables but no version, and one newer
    than this hrtml, before anything is changed.
    """
    version = version_of(conn)
    app = conn.execute("PRAGMA application_id").fetchone()[0]
    if app not in (0, APPLICATION_ID):
        raise StoreError(f"{path} is an SQLite database of another application "
                         f"(application_id {app:#x}), not an hrtml store")
    if version > SCHEMA_VERSION:
        raise StoreError(f"{path} has store schema version {version}, newer than "
                         f"this hrtml knows (up to {SCHEMA_VERSION}); upgrade hrtml to "
                         "open it")
    if version == 0 and conn.execute(
            "SELECT count(*) FROM sqlite_master WHERE name NOT LIKE 'sqlite_%'"
    ).fetchone()[0]:
        raise StoreError(f"{path} is an SQLite database but not an hrtml store "
                         "(it has tables but no store schema version)")
    return version


def check_readable(version: int, path: str) -> None:
    """Refuse, for a reading command, a file it cannot read as it is (never upgrading it)."""
    if version == 0:
        raise StoreError(f"{path} is empty, not an hrtml store (eval, play and study "
                         "create stores)")
    if version < READABLE_FROM:
        raise StoreError(f"{path} has store schema version {version}, older than this "
                         f"hrtml reads ({READABLE_FROM} to {SCHEMA_VERSION}); upgrade it "
                         f"with: hrtml store upgrade {path}")


def migrate(conn: sqlite3.Connection, path: str) -> int:
    """Bring the file on `conn` to `SCHEMA_VERSION` (refusing foreign or newer files).

    Each missing migration runs in its own `BEGIN IMMEDIATE` transaction with
    its `user_version`, so a failed upgrade leaves the previous version and
    two processes opening an old file do not both migrate it. Returns the
    version the file is at.
    """
    version = identify(conn, path)
    if version == SCHEMA_VERSION:
        return version
    # Off while tables are rebuilt (a DROP would cascade); it only changes outside a
    # transaction, and is put back as it was.
    keys = conn.execute("PRAGMA foreign_keys").fetchone()[0]
    conn.execute("PRAGMA foreign_keys = OFF")
    try:
        for number in range(version, SCHEMA_VERSION):
            conn.execute("BEGIN IMMEDIATE")  # another process may be migrating: wait, recheck
            try:
                if version_of(conn) <= number:
                    for statement in statements(MIGRATIONS[number]):
                        conn.execute(statement)
                    broken = conn.execute("PRAGMA foreign_key_check").fetchall()
                    if broken:
                        raise StoreError(f"{path}: migration {number + 1} left rows that "
                                         f"point at nothing ({broken[:3]})")
                    conn.execute(f"PRAGMA user_version = {number + 1}")
                conn.execute("COMMIT")
            except BaseException:
                conn.execute("ROLLBACK")
                raise
    finally:
        conn.execute(f"PRAGMA foreign_keys = {'ON' if keys else 'OFF'}")
    return version_of(conn)
