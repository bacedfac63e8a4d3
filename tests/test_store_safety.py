"""The store under concurrent runs, kills and bad files (issue 14, "The store").

Two evals of one plan at once play each trial once; workers die with their parent; a
resume leaves nothing 'running'; reading commands never write; a foreign, empty, old or
damaged file is one line and stays as it was.
"""

from __future__ import annotations

import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from helpers import built_in_pm

from hrtml_core import evaluation as ev
from hrtml_core.cli import main
from hrtml_core.errors import HrtmlError
from hrtml_core.evaluation.plan import EvalError
from hrtml_core.store import SCHEMA_VERSION, Store, StoreError, TrialInfo, trial_figures
from hrtml_core.store.queries import check_store

HOST = socket.gethostname()


def _info(**kw) -> TrialInfo:
    fields = {"layout": "easy", "mode": "passive", "backend": "rules", "planner": "greedy-dfs",
              "human": "sim", "seed": 1, "seconds": 5, "ticks_planned": 20,
              "participant": "p1", "extra": {"eval": {"order": 0, "params": None}}}
    return TrialInfo(**{**fields, **kw})


def _zombie_pid() -> tuple[int, subprocess.Popen]:
    """A process that has exited but is not reaped yet: it still answers kill(pid, 0)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    for _ in range(200):
        stat = Path(f"/proc/{proc.pid}/stat").read_text()
        if stat[stat.rfind(")") + 2] == "Z":
            break
        time.sleep(0.02)
    return proc.pid, proc


# -- claims ---------------------------------------------------------------------------


def test_a_claimed_trial_is_not_started_twice(tmp_path):
    db = tmp_path / "c.db"
    with Store(db) as first, Store(db) as second:
        second._writer = f"{HOST}:{os.getppid()}:other"  # another live process
        mine, holder = first.claim_trial(_info())
        assert mine is not None and holder is None
        assert second.claim_trial(_info()) == (None, mine)  # running in a live process
        first.finish_trial(mine, 10, 1)
        assert second.claim_trial(_info()) == (None, mine)  # finished: nothing to do
        other, _ = second.claim_trial(_info(seed=2))  # other settings: free
        assert other is not None


def test_a_claim_whose_writer_died_is_taken_over_and_the_old_row_abandoned(tmp_path):
    db = tmp_path / "c.db"
    pid, proc = _zombie_pid()
    with Store(db) as store:
        store._writer = f"{HOST}:{pid}:gone"
        old, _ = store.claim_trial(_info())
        store._writer = f"{HOST}:{os.getpid()}:me"
        new, holder = store.claim_trial(_info())
        assert new is not None and new != old and holder is None
        assert store.trial(old).status == "abandoned"
    proc.wait()


def test_two_identical_evals_at_once_play_every_trial_once(tmp_path):
    db = tmp_path / "twice.db"
    args = [sys.executable, "-m", "hrtml_core.cli", "eval", "--layouts", "easy", "--modes",
            "passive,superactive", "--participants", "3", "--seconds", "5", "--workers", "1",
            "--db", str(db), "--json"]
    Store(db).close()  # both start on an existing store (no race to create the file)
    runs = [subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(2)]
    for proc in runs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    with Store(db) as store:
        finished = [t.settings_key for t in store.trials(status="finished")]
        assert len(finished) == 6 and set(Counter(finished).values()) == {1}
        assert [t for t in store.trials() if t.status == "running"] == []
    assert len(trial_figures(db)) == 6


def test_report_counts_a_trial_stored_twice_once(tmp_path):
    db = tmp_path / "dup.db"
    with Store(db) as store:  # as two runs left it before trials were claimed
        for score in (10, 30):
            trial = store.start_trial(_info())
            store.finish_trial(trial, score, 1)
        people = store.start_trial(_info(human="browser", extra={}))
        store.finish_trial(people, 5, 0)
        again = store.start_trial(_info(human="browser", extra={}))
        store.finish_trial(again, 6, 0)  # people playing the same settings twice: two trials
    figures = trial_figures(db)
    assert [(f.human, f.score) for f in figures] == [("sim", 30), ("browser", 5),
                                                      ("browser", 6)]


# -- kills and resumes ------------------------------------------------------------------


def test_a_resume_leaves_no_row_running_after_a_kill(tmp_path):
    db = tmp_path / "kill.db"
    pm = built_in_pm()
    people = ev.participants(1, "follower", seed=0, pm=pm)
    (spec,) = ev.plan_trials(["easy"], ["passive"], people, seconds=5)
    pid, proc = _zombie_pid()  # the killed worker: exited, not reaped yet
    with Store(db) as store:
        left = store.start_trial(TrialInfo(
            layout="easy", mode="passive", backend="rules", planner="greedy-dfs",
            human="follower", participant=spec.participant, seed=spec.seed, seconds=5,
            ticks_planned=20))
        store._conn.execute("UPDATE trials SET writer = ? WHERE id = ?",
                            (f"{HOST}:{pid}:killed", left))
    run = ev.run_eval([spec], db, pm=pm, workers=1)
    proc.wait()
    assert run.ran == 1 and left in run.crashed_marked
    with Store(db) as store:
        assert {t.status for t in store.trials()} == {"crashed", "finished"}


def test_mark_abandoned_takes_only_dead_writers(tmp_path):
    with Store(tmp_path / "a.db") as store:
        live = store.start_trial(_info(seed=1))
        dead = store.start_trial(_info(seed=2))
        store._conn.execute("UPDATE trials SET writer = 'elsewhere:1:x' WHERE id = ?", (dead,))
        keys = [_info(seed=1).settings_key, _info(seed=2).settings_key]
        assert store.mark_abandoned(keys) == [dead]
        assert store.trial(live).status == "running"


_ORPHAN = """
import os, sys, time
from hrtml_core.evaluation.run import _die_with_parent
pid = os.fork()
if pid == 0:
    _die_with_parent(os.getppid())
    print(os.getpid(), flush=True)
    time.sleep(60)
    os._exit(0)
time.sleep(60)
"""


def test_a_worker_dies_when_its_evaluation_is_killed():
    parent = subprocess.Popen([sys.executable, "-c", _ORPHAN], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    for _ in range(100):
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        os.kill(child, signal.SIGKILL)
        pytest.fail("the orphaned worker kept running")


def test_memory_db_is_one_error(capsys):
    with pytest.raises(EvalError, match="give a file"):
        ev.run_eval([], ":memory:", pm=built_in_pm())
    with pytest.raises(SystemExit) as info:
        main(["eval", "--layouts", "easy", "--participants", "1", "--seconds", "1",
              "--db", ":memory:"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --db :memory:")


# -- files a reader is given ----------------------------------------------------------------


def _foreign(path: Path) -> None:
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA application_id = 1234")
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()


def _tables_only(path: Path) -> None:
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()


def _old(path: Path) -> None:
    from hrtml_core.store import MIGRATIONS

    conn = sqlite3.connect(path)
    for script in MIGRATIONS[:2]:
        conn.executescript(script)
    conn.execute("PRAGMA user_version = 2")
    conn.close()


def _newer(path: Path) -> None:
    Store(path).close()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    conn.close()


def _damaged(path: Path) -> None:
    with Store(path) as store:
        for seed in range(300):
            trial = store.start_trial(_info(seed=seed, extra={"pad": "x" * 500}))
            store.finish_trial(trial, seed, 1)
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.execute("PRAGMA journal_mode = DELETE")
    conn.close()
    data = bytearray(path.read_bytes())
    page = 4096
    data[page * 2: page * 12] = b"\xff" * (page * 10)  # pages 3..12: garbage
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("make,message", [
    (lambda p: p.write_bytes(b""), "is empty, not an hrtml store"),
    (lambda p: p.write_text("hello, not a database\n" * 10), "is not an SQLite database"),
    (_foreign, "of another application"),
    (_tables_only, "has tables but no store schema version"),
    (_old, "older than this hrtml reads .* hrtml store upgrade"),
    (_newer, "newer than this hrtml knows"),
    (_damaged, "cannot read the store .*malformed"),
])
def test_a_reader_refuses_bad_files_in_one_line_and_leaves_them_as_they_were(
        tmp_path, capsys, make, message):
    path = tmp_path / "file.db"
    make(path)
    before = path.read_bytes()
    with pytest.raises(StoreError, match=message) as info:
        trial_figures(path)
    assert "\n" not in str(info.value)
    pytest.importorskip("matplotlib")
    with pytest.raises(SystemExit) as code:
        main(["report", str(path), "--out", str(tmp_path / "out")])
    assert code.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert path.read_bytes() == before
    assert not (tmp_path / "file.db-wal").exists() or message != "is empty, not an hrtml store"


@pytest.mark.parametrize("make", [_foreign, _tables_only, _newer])
def test_a_writer_refuses_a_foreign_file_without_changing_it(tmp_path, make):
    path = tmp_path / "file.db"
    make(path)
    before = path.read_bytes()
    with pytest.raises(StoreError):
        Store(path)
    assert path.read_bytes() == before
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] != "wal" or make is _newer
    conn.close()


def test_report_reads_a_v4_store_as_it_is(tmp_path):
    path = tmp_path / "v4.db"
    with Store(path) as store:
        trial = store.start_trial(_info())
        store.finish_trial(trial, 7, 1)
        store._conn.execute("DROP TABLE trial_claims")
        store._conn.execute("PRAGMA user_version = 4")
    assert check_store(path) == str(path)
    assert [f.score for f in trial_figures(path)] == [7]
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == 4
    conn.close()


def test_store_upgrade_command(tmp_path, capsys):
    path = tmp_path / "old.db"
    _old(path)
    with pytest.raises(SystemExit) as info:
        main(["store", "upgrade", str(path)])
    assert info.value.code in (0, None)
    assert f"schema version 2 -> {SCHEMA_VERSION}" in capsys.readouterr().out
    assert check_store(path)
    for bad in (tmp_path / "missing.db", tmp_path / "empty.db"):
        if bad.name == "empty.db":
            bad.write_bytes(b"")
        with pytest.raises(SystemExit) as info:
            main(["store", "upgrade", str(bad)])
        assert info.value.code == 2
        assert not bad.exists() or bad.read_bytes() == b""


def test_hrtml_errors_of_the_store_are_user_errors():
    assert issubclass(StoreError, HrtmlError)
