"""The SQLite store: round trips, migrations, refusals, batching and the crash guarantee."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hrtml_core.errors import HrtmlError
from hrtml_core.kitchen.state import Event, EventKind
from hrtml_core.store import (
    APPLICATION_ID,
    MIGRATIONS,
    SCHEMA_VERSION,
    AssignmentRow,
    CallRow,
    EventRow,
    MessageRow,
    ModeSwitchRow,
    RevisionRow,
    Store,
    StoreError,
    TickRecord,
    TrialInfo,
    settings_key,
)

ROOT = Path(__file__).resolve().parents[1]


def info(**changes) -> TrialInfo:
    fields = {"layout": "cramped_room", "mode": "passive", "backend": "rules",
              "planner": "astar", "human": "greedy", "seed": 1, "seconds": 60.0,
              "ticks_planned": 240}
    fields.update(changes)
    return TrialInfo(**fields)


def full_tick(tick: int) -> TickRecord:
    return TickRecord(
        tick=tick, robot_action="interact", human_action="up", reward=20, score=20 + tick,
        events=[
            EventRow.from_event(Event(tick, EventKind.DELIVERED, 0, 5, "soup",
                                      ("onion", "onion", "onion"), 20)),
            EventRow.from_event(Event(tick, EventKind.SOUP_READY, None, 2)),
        ],
        messages=[MessageRow(sender="robot", kind="suggestion", text="Grab an onion, please."),
                  MessageRow(sender="human", kind="reply", text="ok ✓")],
        assignments=[AssignmentRow(chef="robot", subtask_id=3, subtask_name="get onion",
                                   instruction="pick up an onion"),
                     AssignmentRow(chef="human")],
        revisions=[RevisionRow(reason="human asked", query_type="instruction",
                               graph={"nodes": [{"id": 0, "name": "get onion"}]},
                               changes=[{"op": "add", "id": 0}])],
        calls=[CallRow(kind="assign", backend="litellm", latency_ms=812.5, tokens_in=900,
                       tokens_out=40, outcome="fallback", fallback=True, attempts=2,
                       error="timeout", request={"messages": ["hi"]}, response=None)],
        mode_switches=[ModeSwitchRow(from_mode="passive", to_mode="active",
                                     reason={"idle_ticks": 12})],
    )


@pytest.fixture
def store(tmp_path: Path):
    with Store(tmp_path / "store.db") as s:
        yield s


# -- round trips -----------------------------------------------------------------

def test_trial_round_trip(store: Store) -> None:
    trial_id = store.start_trial(info(participant="P07", extra={"tick_seconds": 0.25}))
    row = store.trial(trial_id)
    assert (row.layout, row.mode, row.backend, row.planner, row.human, row.seed) == \
        ("cramped_room", "passive", "rules", "astar", "greedy", 1)
    assert row.participant == "P07" and row.status == "running"
    assert row.ticks_planned == 240 and row.ticks_done == 0 and row.soups is None
    assert row.info == info(participant="P07", extra={"tick_seconds": 0.25})
    assert row.settings["extra"] == {"tick_seconds": 0.25}
    assert row.created_at.tzinfo is not None and row.ended_at is None

    store.record_tick(trial_id, TickRecord(tick=0, robot_action="up", human_action="stay",
                                           score=0))
    store.finish_trial(trial_id, score=40, soups=2)
    row = store.trial(trial_id)
    assert (row.status, row.score, row.soups, row.ticks_done) == ("finished", 40, 2, 1)
    assert row.ended_at is not None


def test_every_record_type_round_trips(store: Store) -> None:
    trial_id = store.start_trial(info())
    sent = [full_tick(0), full_tick(1)]
    for record in sent:
        store.record_tick(trial_id, record)

    ticks = store.ticks(trial_id)
    assert [(t.tick, t.robot_action, t.human_action, t.reward, t.score) for t in ticks] == \
        [(r.tick, r.robot_action, r.human_action, r.reward, r.score) for r in sent]
    readers = {"events": store.events, "messages": store.messages,
               "assignments": store.assignments, "revisions": store.revisions,
               "calls": store.backend_calls, "mode_switches": store.mode_switches}
    for field, read in readers.items():
        got = read(trial_id)
        want = [(r.tick, row) for r in sent for row in getattr(r, field)]
        assert len(got) == len(want), field
        for stored, (tick, row) in zip(got, want, strict=True):
            assert stored.trial_id == trial_id and stored.tick == tick
            # A stored row is the row it was written from, plus where it belongs.
            assert stored.model_dump(exclude={"id", "trial_id", "tick"}) == row.model_dump()
            assert type(row).model_validate(
                stored.model_dump(exclude={"id", "trial_id", "tick"})) == row

    event = store.events(trial_id)[0]
    assert (event.kind, event.chef, event.position, event.item, event.ingredients,
            event.points) == ("delivered", 0, 5, "soup", ["onion", "onion", "onion"], 20)
    call = store.backend_calls(trial_id)[0]
    assert call.fallback is True and call.response is None and call.tokens_in == 900
    assert store.trial(trial_id).ticks_done == 2 and store.trial(trial_id).score == 21


def test_backend_calls_of_every_trial(store: Store) -> None:
    first, second = store.start_trial(info(seed=1)), store.start_trial(info(seed=2))
    store.record_tick(second, full_tick(0))
    store.record_tick(first, full_tick(0))
    assert [c.trial_id for c in store.backend_calls()] == [first, second]
    assert store.backend_calls(first)[0].trial_id == first


def test_json_columns_accept_json_text() -> None:
    row = RevisionRow(reason="r", graph_json='{"nodes": []}', changes_json="[1]")
    assert row.graph == {"nodes": []} and row.changes == [1]
    # A call as the reasoning layer logs it (JSON text, "" for nothing) goes in as it is.
    logged = {"kind": "assign", "backend": "rules", "latency_ms": 0.4, "tokens_in": 0,
              "tokens_out": 0, "outcome": "ok", "fallback": False, "attempts": 1, "error": "",
              "request_json": '{"chef": "robot"}', "response_json": ""}
    call = CallRow.model_validate(logged)
    assert call.request == {"chef": "robot"} and call.response is None


def test_survey_answers(store: Store) -> None:
    trial_id = store.start_trial(info(participant="P01"))
    store.add_survey_answer("P01", "trust", 5, trial_id=trial_id)
    store.add_survey_answer("P01", "comment", "it waited for me")
    store.add_survey_answer("P02", "trust", 3.5)
    answers = store.survey_answers(participant="P01")
    assert [(a.question_id, a.answer, a.trial_id) for a in answers] == \
        [("trust", 5, trial_id), ("comment", "it waited for me", None)]
    assert [a.answer for a in store.survey_answers(trial_id=trial_id)] == [5]
    assert len(store.survey_answers()) == 3
    with pytest.raises(StoreError, match="trial 999"):
        store.add_survey_answer("P01", "trust", 1, trial_id=999)


def test_trial_metrics(store: Store) -> None:
    trial_id = store.start_trial(info())
    assert store.metrics(trial_id) == {}
    store.record_metrics(trial_id, {"reading_ticks": 12, "initial_mode": "passive"})
    store.record_metrics(trial_id, {"reading_ticks": 14.5, "note": None})  # set again: replaced
    store.finish_trial(trial_id, 0, 0)
    store.record_metrics(trial_id, {"computed_later": 3})  # a finished trial takes them too
    assert store.metrics(trial_id) == {"computed_later": 3, "initial_mode": "passive",
                                       "note": None, "reading_ticks": 14.5}
    assert store.survey_answers() == []  # metrics are not survey answers
    with pytest.raises(StoreError, match="trial 999"):
        store.record_metrics(999, {"reading_ticks": 1})
    with pytest.raises(StoreError, match="number or text"):
        store.record_metrics(trial_id, {"reading_ticks": [1, 2]})
    with pytest.raises(StoreError, match="metric name"):
        store.record_metrics(trial_id, {"": 1})
    assert store.metrics(trial_id)["reading_ticks"] == 14.5  # refused writes change nothing


def test_trial_filters(store: Store) -> None:
    a = store.start_trial(info(mode="active"))
    b = store.start_trial(info(mode="passive", participant="P1"))
    assert [t.id for t in store.trials(mode="active")] == [a]
    assert [t.id for t in store.trials(participant=None)] == [a]
    assert [t.id for t in store.trials(participant="P1", status="running")] == [b]
    assert [t.id for t in store.trials()] == [a, b]
    with pytest.raises(StoreError, match="unknown trial filter colour; known: .*layout"):
        store.trials(colour="red")
    with pytest.raises(StoreError, match="no trial 42"):
        store.trial(42)


# -- refusals ----------------------------------------------------------------------

def test_refused_writes_leave_nothing_behind(store: Store) -> None:
    trial_id = store.start_trial(info())
    store.record_tick(trial_id, full_tick(0))
    with pytest.raises(StoreError, match="tick 0 of trial"):
        store.record_tick(trial_id, full_tick(0))  # the tick row collides, after the update
    assert store.trial(trial_id).ticks_done == 1 and len(store.events(trial_id)) == 2
    with pytest.raises(StoreError, match="no trial 99"):
        store.record_tick(99, full_tick(0))
    store.finish_trial(trial_id, score=0, soups=0, status="aborted")
    with pytest.raises(StoreError, match="trial 1 is aborted, not running"):
        store.record_tick(trial_id, full_tick(1))
    with pytest.raises(StoreError, match="is aborted, not running"):
        store.finish_trial(trial_id, score=0, soups=0)
    with pytest.raises(StoreError, match="not 'running'"):
        store.finish_trial(trial_id, score=0, soups=0, status="running")  # type: ignore[arg-type]
    with pytest.raises(StoreError, match="not JSON serialisable"):
        store.record_tick(store.start_trial(info()), TickRecord(
            tick=0, robot_action="up", human_action="up",
            revisions=[RevisionRow(reason="r", graph=object())]))
    assert len(store.ticks(trial_id)) == 1


def test_rows_are_validated() -> None:
    with pytest.raises(ValueError):
        MessageRow(sender="dog", kind="chat", text="woof")
    with pytest.raises(ValueError):
        CallRow(kind="assign", backend="rules", latency_ms=1, outcome="maybe")
    with pytest.raises(ValueError):
        EventRow(kind="picked", colour="red")  # extra fields are typos


# -- files, WAL and migrations -----------------------------------------------------------

def test_wal_and_pragmas(tmp_path: Path) -> None:
    with Store(tmp_path / "deep" / "er" / "s.db") as store:
        assert store.journal_mode == "wal"
        conn = store._conn
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert conn.execute("PRAGMA synchronous").fetchone()[0] == 1  # NORMAL
        assert conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1
        assert store.schema_version == SCHEMA_VERSION == 6
    conn = sqlite3.connect(tmp_path / "deep" / "er" / "s.db")
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"  # WAL sticks to the file
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID


def test_memory_store() -> None:
    with Store(":memory:") as store:
        trial_id = store.start_trial(info())
        store.record_tick(trial_id, full_tick(0))
        assert len(store.events(trial_id)) == 2


def test_v1_database_is_upgraded(tmp_path: Path) -> None:
    path = tmp_path / "old.db"
    conn = sqlite3.connect(path)
    conn.executescript(MIGRATIONS[0])  # the first release's schema, as it wrote it
    conn.execute("PRAGMA user_version = 1")
    conn.execute(
        "INSERT INTO trials (created_at, layout, mode, backend, planner, human, seed, "
        "settings_json, settings_key, status, ticks_planned, ticks_done, score, soups) "
        "VALUES ('2024-05-01T10:00:00+00:00', 'cramped_room', 'passive', 'rules', 'astar', "
        "'greedy', 3, ?, 'k', 'finished', 10, 10, 20, 1)",
        (info(seed=3).model_dump_json(),))
    conn.commit()
    conn.close()

    with Store(path) as store:
        assert store.schema_version == SCHEMA_VERSION
        (old,) = store.trials()
        assert (old.seed, old.status, old.score, old.writer) == (3, "finished", 20, None)
        store.add_survey_answer("P1", "fluency", 4, trial_id=old.id)
        assert store.survey_answers()[0].answer == 4
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    with Store(path) as store:  # opening an up-to-date store changes nothing
        assert store.schema_version == SCHEMA_VERSION and len(store.survey_answers()) == 1


def _old_store(path: Path, version: int) -> sqlite3.Connection:
    """A file as a release with `version` migrations wrote it (one finished trial, id 1)."""
    conn = sqlite3.connect(path)
    for script in MIGRATIONS[:version]:
        conn.executescript(script)
    conn.execute(f"PRAGMA user_version = {version}")
    conn.execute(
        "INSERT INTO trials (created_at, layout, mode, backend, planner, human, seed, "
        "settings_json, settings_key, status, ticks_planned, ticks_done, score, soups) "
        "VALUES ('2024-05-01T10:00:00+00:00', 'easy', 'adaptive', 'rules', 'greedy-dfs', "
        "'sim', 3, ?, 'k', 'finished', 10, 10, 20, 1)", (info(seed=3).model_dump_json(),))
    return conn


def test_v2_database_is_upgraded_and_its_metric_answers_move(tmp_path: Path) -> None:
    path = tmp_path / "v2.db"
    conn = _old_store(path, 2)
    rows = [  # how evaluation kept per-trial metrics before version 3
        (1, "sim0-000", "metric:reading_ticks", 7),
        (1, "sim0-000", "metric:initial_mode", "passive"),
        (1, "sim0-000", "metric:reading_ticks", 9),  # written twice: the last one counted
        (1, "sim0-000", "fluency", 4),  # a real answer stays
        (None, "sim0-000", "metric:overall", 1),  # not about a trial: stays an answer
    ]
    conn.executemany("INSERT INTO survey_answers (trial_id, participant, question_id, answer, "
                     "created_at) VALUES (?, ?, ?, ?, '2024-05-01T10:01:00+00:00')", rows)
    conn.commit()
    conn.close()

    with Store(path) as store:
        assert store.schema_version == SCHEMA_VERSION == 6
        assert store.metrics(1) == {"initial_mode": "passive", "reading_ticks": 9}
        assert [(a.trial_id, a.question_id, a.answer) for a in store.survey_answers()] == \
            [(1, "fluency", 4), (None, "metric:overall", 1)]
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == 6


def test_reading_figures_of_a_v2_file_names_the_upgrade_and_changes_nothing(
        tmp_path: Path) -> None:
    from hrtml_core.store import trial_figures

    path = tmp_path / "v2.db"
    conn = _old_store(path, 2)
    conn.execute("INSERT INTO survey_answers (trial_id, participant, question_id, answer, "
                 "created_at) VALUES (1, 'P1', 'metric:reading_ticks', 5, '2024')")
    conn.commit()
    conn.close()
    before = path.read_bytes()
    with pytest.raises(StoreError, match=rf"version 2, older .* hrtml store upgrade {path}"):
        trial_figures(path)
    assert path.read_bytes() == before  # a reader never migrates
    with Store(path) as store:  # what `hrtml store upgrade` does
        assert store.schema_version == SCHEMA_VERSION
    (figures,) = trial_figures(path)
    assert figures.metrics == {"reading_ticks": 5} and figures.simulated  # human 'sim'


def test_newer_database_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "new.db"
    Store(path).close()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 5}")
    conn.close()
    with pytest.raises(StoreError, match=rf"schema version {SCHEMA_VERSION + 5}, newer than "
                                         rf"this hrtml knows \(up to {SCHEMA_VERSION}\)") as err:
        Store(path)
    assert isinstance(err.value, HrtmlError) and str(path) in str(err.value)


def test_non_database_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "notes.db"
    path.write_text("these are my notes, not a database\n" * 100)
    with pytest.raises(StoreError, match="is not an SQLite database"):
        Store(path)
    assert path.read_text().startswith("these are my notes")  # untouched


def test_foreign_sqlite_database_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "other.db"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE recipes (name TEXT)")
    conn.commit()
    conn.close()
    with pytest.raises(StoreError, match="not an hrtml store"):
        Store(path)
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA application_id = 1234")
    conn.close()
    with pytest.raises(StoreError, match="another application"):
        Store(path)


def test_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="cannot open store"):
        Store(tmp_path)


# -- evaluation: settings keys and batching -----------------------------------------------

def test_settings_key_lookup(store: Store) -> None:
    key = info().settings_key
    assert key == settings_key(layout="cramped_room", mode="passive", human="greedy",
                               participant=None, seed=1, seconds=60, backend="rules",
                               planner="astar")  # 60 and 60.0 are the same trial
    assert info(extra={"note": "x"}, ticks_planned=1).settings_key == key  # not defining
    assert info(seed=2).settings_key != key and info(participant="P").settings_key != key
    assert store.find_finished(key) is None
    running = store.start_trial(info())
    assert store.find_finished(key) is None  # running is not finished
    store.finish_trial(running, score=0, soups=0, status="aborted")
    assert store.find_finished(key) is None
    done = store.start_trial(info())
    store.finish_trial(done, score=20, soups=1)
    assert store.find_finished(key) == done
    assert store.trials(settings_key=key)[-1].id == done
    other = store.start_trial(info(seed=9))
    store.finish_trial(other, score=0, soups=0)
    assert store.find_finished(key) == done


def test_commit_every_batches_and_flushes(tmp_path: Path) -> None:
    path = tmp_path / "batch.db"
    reader = sqlite3.connect(path)  # another connection sees only what is committed
    with Store(path, commit_every=3) as store:
        trial_id = store.start_trial(info())

        def count() -> int:
            return reader.execute("SELECT count(*) FROM ticks").fetchone()[0]

        for t in range(4):
            store.record_tick(trial_id, full_tick(t))
        assert count() == 3 and len(store.ticks(trial_id)) == 4
        with pytest.raises(StoreError):  # a bad tick inside a batch undoes itself only
            store.record_tick(trial_id, full_tick(2))
        store.record_tick(trial_id, full_tick(4))
        assert count() == 3
        store.finish_trial(trial_id, score=1, soups=0)  # commits the pending ticks
        assert count() == 5
        assert reader.execute("SELECT count(*) FROM events").fetchone()[0] == 10
        store.record_tick(store.start_trial(info()), full_tick(0))
    assert reader.execute("SELECT count(*) FROM ticks").fetchone()[0] == 6  # close() commits
    with pytest.raises(StoreError, match="at least 1"):
        Store(":memory:", commit_every=0)


def test_live_trials_are_not_marked_crashed(store: Store) -> None:
    trial_id = store.start_trial(info())
    assert store.mark_crashed_trials() == []
    assert store.trial(trial_id).status == "running"
    store._conn.execute("UPDATE trials SET writer = 'elsewhere:1:abc' WHERE id = ?", (trial_id,))
    assert store.mark_crashed_trials() == [trial_id]  # a copied file: its writer is gone


# -- the crash guarantee ---------------------------------------------------------------

WRITER = textwrap.dedent("""
    import sys, time
    from hrtml_core.store import EventRow, Store, TickRecord, TrialInfo
    store = Store(sys.argv[1])
    trial = store.start_trial(TrialInfo(layout="cramped_room", mode="passive", backend="rules",
                                        planner="astar", human="greedy", seed=0, seconds=600,
                                        ticks_planned=100000))
    print("trial", trial, flush=True)
    for tick in range(100000):
        store.record_tick(trial, TickRecord(
            tick=tick, robot_action="up", human_action="stay", score=tick,
            events=[EventRow(kind="picked", chef=0, position=1, item="onion"),
                    EventRow(kind="placed", chef=1, position=2, item="dish")]))
        print(tick, flush=True)
        time.sleep(float(sys.argv[2]))
""")


@pytest.mark.parametrize("sleep", [0.002, 0.0], ids=["paced", "flat-out"])
def test_a_killed_writer_loses_at_most_the_current_tick(tmp_path: Path, sleep: float) -> None:
    path = tmp_path / "crash.db"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path), str(sleep)],
                            stdout=subprocess.PIPE, text=True, env=env)
    try:
        first = proc.stdout.readline().split()
        assert first[0] == "trial", first
        trial_id = int(first[1])
        printed = [int(proc.stdout.readline()) for _ in range(40)]
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)  # reaped: its pid is no longer alive
        printed += [int(line) for line in proc.stdout.read().split()]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    last = printed[-1]
    assert printed == list(range(last + 1))

    with Store(path) as store:
        assert store._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        ticks = [t.tick for t in store.ticks(trial_id)]
        assert ticks[: last + 1] == list(range(last + 1))
        assert len(ticks) in (last + 1, last + 2)  # at most the tick being printed
        events = store.events(trial_id)
        assert len(events) == 2 * len(ticks)  # every tick whole, with its events
        assert [e.tick for e in events] == [t for t in ticks for _ in (0, 1)]
        trial = store.trial(trial_id)
        assert trial.status == "running" and trial.ticks_done == len(ticks)
        assert trial.score == ticks[-1]

        assert store.mark_crashed_trials() == [trial_id]
        assert store.trial(trial_id).status == "crashed"
        assert store.mark_crashed_trials() == []


def test_a_store_belongs_to_its_thread(store: Store) -> None:
    import threading

    errors: list[BaseException] = []

    def write() -> None:
        try:
            store.start_trial(info())
        except BaseException as error:  # noqa: BLE001 - collected for the assertion
            errors.append(error)

    thread = threading.Thread(target=write)
    thread.start()
    thread.join()
    assert len(errors) == 1 and isinstance(errors[0], sqlite3.ProgrammingError)
    assert store.trials() == []


def test_v3_store_gains_the_abandoned_status_and_keeps_every_row(tmp_path: Path) -> None:
    path = tmp_path / "v3.db"
    conn = _old_store(path, 3)
    conn.execute("PRAGMA foreign_keys = ON")
    conn.executemany("INSERT INTO ticks (trial_id, tick, robot_action, human_action, reward, "
                     "score) VALUES (1, ?, 'stay', 'up', 0, 0)", [(t,) for t in range(10)])
    conn.execute("INSERT INTO trial_metrics (trial_id, name, value) VALUES (1, 'x', 2)")
    conn.commit()
    conn.close()
    with Store(path) as store:
        assert store.schema_version == SCHEMA_VERSION
        assert len(store.ticks(1)) == 10 and store.metrics(1) == {"x": 2}
        trial = store.start_trial(info(seed=4))
        store.finish_trial(trial, 0, 0, status="abandoned")
        assert store.trial(trial).status == "abandoned"
        # the rows of the old trial still belong to it: foreign keys are on again
        assert store._conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1
        assert store._conn.execute("PRAGMA foreign_key_check").fetchall() == []
