"""Trial executors: `hrtml eval --executor local|ray` play the same trials into the same rows.

The Ray tests start one local Ray instance (2 CPUs, no dashboard) for the module; the
executor joins it and leaves it running (it only stops an instance it started itself).
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from helpers import built_in_pm
from typer.testing import CliRunner

from hrtml_core import evaluation as ev
from hrtml_core.cli import make_app
from hrtml_core.evaluation.shipped import FAILURE_METRIC
from hrtml_core.plugins import get_plugin_manager
from hrtml_core.store import Store

ray = pytest.importorskip("ray", reason="the ray extra is not installed")
from hrtml_plugins.executors.ray_executor import (
    RETRIES,
    LLMSlots,
    RayExecutor,
    SlotLimited,
    play_task,
)

runner = CliRunner()


@pytest.fixture(scope="module")
def local_ray():
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    yield ray
    if started:
        ray.shutdown()


def small_plan(seconds: float = 8, modes: tuple[str, ...] = ("passive", "active", "adaptive"),
               participants: int = 1) -> list[ev.TrialSpec]:
    pm = built_in_pm()
    people = ev.participants(participants, "sim", seed=3, pm=pm)
    return ev.plan_trials(["easy"], list(modes), people, seed=3, seconds=seconds)


def trial_rows(db: Path) -> dict[str, Any]:
    """Every row of every trial, by settings key, without ids, times and measured latency."""
    out = {}
    with Store(db, readonly=True) as store:
        for t in store.trials():
            out[t.settings_key] = {
                "trial": t.model_dump(exclude={"id", "created_at", "ended_at", "writer"}),
                "metrics": store.metrics(t.id),
                **{name: [r.model_dump(exclude={"id", "trial_id", "latency_ms"})
                          for r in read(t.id)]
                   for name, read in (("ticks", store.ticks), ("events", store.events),
                                      ("messages", store.messages),
                                      ("assignments", store.assignments),
                                      ("revisions", store.revisions),
                                      ("calls", store.backend_calls),
                                      ("switches", store.mode_switches))}}
    return out


def test_a_ray_sweep_stores_what_the_local_executor_stores(local_ray, tmp_path):
    plan = small_plan()
    local = ev.run_eval(plan, tmp_path / "local.db", pm=built_in_pm(), workers=1)
    on_ray = ev.run_eval(plan, tmp_path / "ray.db", pm=built_in_pm(),
                         executor=RayExecutor(ev.ExecutorOptions()))
    assert (local.ran, on_ray.ran, on_ray.failed, on_ray.executor) == (3, 3, [], "ray")
    mine, theirs = trial_rows(tmp_path / "local.db"), trial_rows(tmp_path / "ray.db")
    assert mine.keys() == theirs.keys() == {s.key for s in plan}
    for key in mine:
        assert mine[key] == theirs[key]  # trial by trial, row by row
    assert any(len(rows["calls"]) and len(rows["ticks"]) == 32 for rows in mine.values())
    # A rerun on either store skips every trial.
    again = ev.run_eval(plan, tmp_path / "ray.db", pm=built_in_pm(),
                        executor=RayExecutor(ev.ExecutorOptions()))
    assert (again.ran, again.skipped) == (0, 3)


def _flaky_task(folder: str):
    """A task body that kills its worker the first time it plays 'active' and always raises
    on 'adaptive' (pickled by value: a closure)."""

    def task(spec: ev.TrialSpec, load_entry_points: bool, slots: Any = None) -> Any:
        if spec.mode == "adaptive":
            raise RuntimeError(f"no kitchen for {spec.participant}")
        marker = Path(folder) / f"{spec.key}.died"
        if spec.mode == "active" and not marker.exists():
            marker.write_text("once")
            os._exit(3)  # the worker process dies mid-task
        return play_task(spec, load_entry_points, slots)

    return task


def test_a_failing_task_is_retried_then_recorded_failed(local_ray, tmp_path):
    plan = small_plan()
    db = tmp_path / "flaky.db"
    executor = RayExecutor(ev.ExecutorOptions(), task=_flaky_task(str(tmp_path)))
    results = {r.key: r for r in executor.run(plan, ev.EvalJob(str(db), built_in_pm()))}
    by_mode = {s.mode: results[s.key] for s in plan}
    assert by_mode["passive"].error is None and by_mode["passive"].attempts == 1
    assert by_mode["active"].error is None and by_mode["active"].attempts == 2  # a worker died
    failed = by_mode["adaptive"]
    assert failed.trial_id is None and failed.attempts == RETRIES + 1
    assert failed.error == "RuntimeError: no kitchen for " + plan[0].participant
    with Store(db, readonly=True) as store:
        status = {t.mode: t for t in store.trials()}
        assert {m: t.status for m, t in status.items()} == {
            "passive": "finished", "active": "finished", "adaptive": "crashed"}
        assert store.metrics(status["adaptive"].id)[FAILURE_METRIC] == failed.error
    # run_eval counts it failed and goes on; a rerun plays only the failed trial again.
    run = ev.run_eval(plan, db, pm=built_in_pm(),
                      executor=RayExecutor(ev.ExecutorOptions(), task=_flaky_task(
                          str(tmp_path))))
    assert (run.skipped, run.ran, len(run.failed)) == (2, 0, 1)
    assert run.failed[0][0].mode == "adaptive"


def test_hosted_calls_wait_for_a_slot_of_the_cluster(local_ray):
    slots = LLMSlots.remote(1)
    ray.get(slots.acquire.remote())
    second = slots.acquire.remote()
    ready, _ = ray.wait([second], timeout=1.0)
    assert not ready  # the one slot is taken
    ray.get(slots.release.remote())
    ray.get(second)
    assert ray.get(slots.figures.remote()) == {"limit": 1, "busy": 1, "peak": 1}


def test_a_slot_limited_backend_makes_one_hosted_call_at_a_time(local_ray):
    class Hosted:
        name = "litellm:test/model"
        inline = False

        def __init__(self) -> None:
            self.now = self.most = self.calls = 0
            self.lock = threading.Lock()

        def complete(self, request: Any) -> Any:
            with self.lock:
                self.now += 1
                self.most = max(self.most, self.now)
            time.sleep(0.02)  # a call in flight, so that overlapping ones would show
            with self.lock:
                self.now -= 1
                self.calls += 1
            return request

    hosted = Hosted()
    backend = SlotLimited(hosted, LLMSlots.remote(1))
    threads = [threading.Thread(target=lambda: [backend.complete(i) for i in range(3)])
               for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    assert (hosted.calls, hosted.most) == (12, 1)
    assert backend.name == "litellm:test/model" and backend.inline is False  # passed through


def _finished(db: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return conn.execute("SELECT count(*) FROM trials WHERE status = 'finished'"
                                ).fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def test_killing_the_driver_midway_then_rerunning_resumes(local_ray, tmp_path):
    """The killed driver started its own Ray instance; the rerun joins the tests' one
    (`--address`), so both ways of getting a cluster are used."""
    db = tmp_path / "killed.db"
    args = [sys.executable, "-m", "hrtml_core.cli", "eval", "--executor", "ray", "--layouts",
            "easy,medium", "--modes", "passive,active,adaptive", "--participants", "2",
            "--seconds", "20", "--db", str(db), "--json", "-q"]
    log = (tmp_path / "driver.log").open("w")
    driver = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=log,
                              start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while _finished(db) < 2 and driver.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert driver.poll() is None, (tmp_path / "driver.log").read_text()[-2000:]
        os.kill(driver.pid, signal.SIGKILL)  # the driver alone, mid-sweep
        driver.wait(10)
    finally:
        try:  # Ray's agents outlive a killed driver: end the session this test started
            os.killpg(driver.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        log.close()
    done = _finished(db)
    assert 2 <= done < 12
    address = local_ray.get_runtime_context().gcs_address
    rerun = subprocess.run([*args[:-1], "--address", address], check=False,
                           capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert f"12 trials: {12 - done} run, {done} already in the store, 0 failed" in rerun.stderr
    with Store(db, readonly=True) as store:
        finished = [t for t in store.trials() if t.status == "finished"]
        assert len({t.settings_key for t in finished}) == len(finished) == 12
        assert {t.status for t in store.trials()} <= {"finished", "crashed"}


@pytest.mark.parametrize(("args", "message"), [
    (["--executor", "dask"], ("error: --executor: unknown executor 'dask'; known executors: "
                              "local, ray")),
    (["--address", "auto"], "error: --address is not an option of the local executor"),
    (["--max-concurrent-llm", "4"], ("error: --max-concurrent-llm is not an option of the "
                                     "local executor")),
    (["--executor", "ray", "--max-concurrent-llm", "0"],
     "error: --max-concurrent-llm must be at least 1, not 0"),
    (["--store-calls", "some"], "error: --store-calls is compact or full, not 'some'"),
    (["--executor", "ray", "--address", "127.0.0.1:1"],
     "error: --address 127.0.0.1:1: no Ray cluster answers there"),
    (["--executor", "ray", "--address", "head-node"], "error: --address 'head-node': give auto, "),
    (["--executor", "ray", "--address", "10.0.0.1:99999"],
     "error: --address '10.0.0.1:99999': give auto, "),
    (["--executor", " "], "error: --executor is empty"),
])
def test_bad_executor_options_are_one_line_before_any_work(args, message, tmp_path):
    db = tmp_path / "never.db"
    result = runner.invoke(make_app(), ["eval", "--db", str(db), *args],
                           obj=get_plugin_manager(load_entry_points=False))
    assert result.exit_code == 2
    assert result.stderr.strip().startswith(message), result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not db.exists()


def test_ray_missing_is_one_line_naming_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the extra were not installed
    monkeypatch.delitem(sys.modules, "hrtml_plugins.executors.ray_executor")
    result = runner.invoke(make_app(), ["eval", "--executor", "ray", "--db",
                                        str(tmp_path / "x.db")],
                           obj=get_plugin_manager(load_entry_points=False))
    assert result.exit_code == 2
    assert result.stderr.strip() == \
        "error: the ray executor needs ray: pip install 'hrtml[ray]'"


def test_register_executors_adds_an_engine(tmp_path):
    """Another engine is one `register_executors` plugin; run_eval uses what it yields."""
    from hrtml_core.hookspecs import hookimpl

    class Serial:
        name = "serial"
        workers = 1

        def __init__(self, options: ev.ExecutorOptions) -> None:
            self.seen: list[str] = []

        def run(self, pending, job):
            with Store(job.db) as store:
                for spec in pending:
                    self.seen.append(spec.key)
                    yield ev.run_trial(spec, store, job.pm)

        def close(self) -> None:
            pass

    class Plugin:
        @hookimpl
        def register_executors(self, register):
            register("serial", Serial)

    pm = get_plugin_manager(load_entry_points=False)
    pm.register(Plugin(), name="serial-plugin")
    executor = ev.build_executor("serial", ev.ExecutorOptions(), pm)
    plan = small_plan(seconds=3, modes=("passive",))
    run = ev.run_eval(plan, tmp_path / "serial.db", pm=pm, executor=executor)
    assert executor.seen == [plan[0].key] and run.ran == 1 and run.executor == "serial"
    assert json.dumps(pm.registry("executor").names()) == '["local", "ray", "serial"]'
