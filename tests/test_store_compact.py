"""Compact call storage (schema 6) changes the file's size, not what anyone reads from it.

One small evaluation is stored three ways: with every call's text inline (`--store-calls
full`, what every store held before version 6), compact as it is played (the default), and
full then compacted by `hrtml store upgrade --compact`; copies of the full one are turned
back into version 5 and version 4 files. Reports, replays, the metrics and the recorded
answers the replay backend gives must be the same from all of them.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest
from helpers import built_in_pm

from hrtml_core import evaluation as ev
from hrtml_core.cli import main
from hrtml_core.store import SCHEMA_VERSION, Store
from hrtml_core.store.queries import simulated_names
from hrtml_core.store.texts import RULES_BACKENDS
from hrtml_core.web.replay import frames


@pytest.fixture(scope="module")
def stores(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("compact")
    pm = built_in_pm()
    people = ev.participants(2, "sim", seed=5, pm=pm)
    plan = ev.plan_trials(["easy"], ["passive", "superactive", "adaptive"], people, seed=5,
                          seconds=12)
    paths = {name: folder / f"{name}.db" for name in ("full", "compact")}
    for name, path in paths.items():
        run = ev.run_eval(plan, path, pm=pm, workers=1, store_calls=name)  # type: ignore[arg-type]
        assert run.ran == len(plan) and not run.failed
    paths["upgraded"] = folder / "upgraded.db"
    shutil.copy(paths["full"], paths["upgraded"])
    with pytest.raises(SystemExit) as done:
        main(["store", "upgrade", "--compact", str(paths["upgraded"])])
    assert done.value.code in (0, None)
    paths["v5"] = folder / "v5.db"
    shutil.copy(paths["full"], paths["v5"])
    conn = sqlite3.connect(paths["v5"])  # what a version 5 hrtml wrote: no references
    conn.executescript("ALTER TABLE backend_calls DROP COLUMN request_ref; "
                       "ALTER TABLE backend_calls DROP COLUMN response_ref; "
                       "DROP TABLE call_texts; PRAGMA user_version = 5;")
    conn.close()
    paths["v4"] = folder / "v4.db"
    shutil.copy(paths["v5"], paths["v4"])
    conn = sqlite3.connect(paths["v4"])  # and version 4: no claims either
    conn.executescript("DROP TABLE trial_claims; PRAGMA user_version = 4;")
    conn.close()
    return paths


def report_text(db: Path, out: Path) -> dict[str, bytes]:
    """Every file of the report but README.txt (which names the store), by name."""
    from hrtml_core.report import write_report

    report = write_report(db, out, simulated=simulated_names(built_in_pm()))
    return {Path(f).name: (out / Path(f).name).read_bytes() for f in report.files
            if Path(f).name != "README.txt"}


def test_reports_and_metrics_are_the_same_however_calls_are_kept(stores, tmp_path):
    reports = {name: report_text(db, tmp_path / name) for name, db in stores.items()}
    assert reports["full"] and "trials.csv" in reports["full"]
    assert reports["compact"] == reports["upgraded"] == reports["v5"] == reports["v4"] == \
        reports["full"]
    rows = {}
    for name, db in stores.items():
        with Store(db, readonly=True) as store:
            ids = [t.id for t in store.trials()]
        rows[name] = json.dumps(ev.summarize(ev.trial_metrics(db, ids)), sort_keys=True)
    assert len(set(rows.values())) == 1


def test_replays_are_the_same_however_calls_are_kept(stores):
    with Store(stores["full"], readonly=True) as store:
        ids = [t.id for t in store.trials()]
    for trial_id in ids:
        want = frames(str(stores["full"]), trial_id)
        for name in ("compact", "upgraded", "v5", "v4"):
            assert frames(str(stores[name]), trial_id) == want, (name, trial_id)


def test_compact_calls_keep_every_answer_and_model_request(stores):
    """What the replay backend reads (the answers) is kept; only rules requests go."""
    def calls(name: str) -> list:
        with Store(stores[name], readonly=True) as store:
            return store.backend_calls()

    full, compact, upgraded, v5 = (calls(n) for n in ("full", "compact", "upgraded", "v5"))
    assert full and len(full) == len(compact) == len(upgraded) == len(v5)
    for was, now, redone, old in zip(full, compact, upgraded, v5, strict=True):
        assert now.response == was.response == redone.response == old.response
        assert was.request is not None and old.request == was.request
        kept = None if was.backend in RULES_BACKENDS else was.request
        assert now.request == redone.request == kept
        assert now.model_dump(exclude={"request", "latency_ms"}) == \
            was.model_dump(exclude={"request", "latency_ms"})


def call_bytes(db: Path) -> int:
    """Bytes of call text a store holds: inline JSON plus compressed bodies."""
    conn = sqlite3.connect(db)
    try:
        inline = conn.execute("SELECT sum(length(request_json) + length(response_json)) "
                              "FROM backend_calls").fetchone()[0]
        bodies = conn.execute("SELECT coalesce(sum(length(body)), 0) FROM call_texts"
                              ).fetchone()[0]
    finally:
        conn.close()
    return int(inline) + int(bodies)


def test_a_compact_store_is_much_smaller(stores):
    full = call_bytes(stores["full"])
    assert call_bytes(stores["compact"]) * 10 < full
    assert call_bytes(stores["upgraded"]) == call_bytes(stores["compact"])
    with Store(stores["compact"], readonly=True) as store:
        assert store.schema_version == SCHEMA_VERSION
        texts = store._conn.execute("SELECT count(*) FROM call_texts").fetchone()[0]
    assert 0 < texts < len(store_calls(stores["compact"]))  # answers are kept once each


def store_calls(db: Path) -> list:
    with Store(db, readonly=True) as store:
        return store.backend_calls()


def test_model_calls_keep_their_texts_by_reference(tmp_path):
    from hrtml_core.store import CallRow, TickRecord, TrialInfo

    request = {"messages": [{"role": "user", "content": "which onion? " * 50}]}
    call = CallRow(kind="assign", backend="litellm", latency_ms=900.0, outcome="ok",
                   request=request, response={"subtask": 3})
    with Store(tmp_path / "m.db") as store:
        trial = store.start_trial(TrialInfo(layout="easy", mode="passive", backend="litellm",
                                            planner="greedy-dfs", human="greedy", seed=1,
                                            seconds=5, ticks_planned=2))
        for tick in range(2):  # the same texts twice: stored once
            store.record_tick(trial, TickRecord(tick=tick, robot_action="stay",
                                                human_action="stay", calls=[call]))
        (count,) = store._conn.execute("SELECT count(*) FROM call_texts").fetchone()
        inline = store._conn.execute("SELECT DISTINCT request_json, response_json FROM "
                                     "backend_calls").fetchall()
        assert [(c.request, c.response) for c in store.backend_calls(trial)] == \
            [(request, {"subtask": 3})] * 2
    assert count == 2 and inline == [("null", "null")]
    with Store(tmp_path / "f.db", calls="full") as store:
        trial = store.start_trial(TrialInfo(layout="easy", mode="passive", backend="rules",
                                            planner="greedy-dfs", human="greedy", seed=1,
                                            seconds=5, ticks_planned=2))
        store.record_tick(trial, TickRecord(tick=0, robot_action="stay", human_action="stay",
                                            calls=[call.model_copy(update={"backend":
                                                                           "rules"})]))
        assert store.backend_calls(trial)[0].request == request  # full keeps everything
