"""`hrtml eval`: the design played headless, in parallel, into the store, resumable."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import built_in_pm
from typer.testing import CliRunner

import hrtml_core
from hrtml_core import evaluation as ev
from hrtml_core.cli import make_app
from hrtml_core.store import ModeSwitchRow, Store, TickRecord, TrialInfo

runner = CliRunner()
SMALL = ["eval", "--layouts", "easy", "--modes", "passive,superactive", "--participants", "2",
         "--seconds", "10", "--workers", "2"]
JSON_KEYS = {"layout", "mode", "human", "trials", "score_mean", "score_sd", "soups_mean",
             "robot_messages_mean", "reading_ticks_mean", "fallbacks_mean"}


@pytest.fixture(scope="module")
def small_eval(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict]]:
    """The small eval of the tests, run once through the CLI with two workers."""
    db = tmp_path_factory.mktemp("eval") / "small.db"
    result = runner.invoke(make_app(), [*SMALL, "--db", str(db), "--json"])
    assert result.exit_code == 0, result.output
    return db, json.loads(result.stdout)


def test_small_eval_json_rows(small_eval):
    _, rows = small_eval
    assert [(r["layout"], r["mode"]) for r in rows] == [("easy", "passive"),
                                                        ("easy", "superactive")]
    for row in rows:
        assert JSON_KEYS <= set(row)
        assert row["trials"] == 2 and row["human"] == "sim"
        assert row["score_mean"] is not None and row["score_sd"] is not None
        assert row["reading_ticks_mean"] is not None  # the eval records it for every trial
    # superactive talks with every assignment, passive only when spoken to.
    assert rows[1]["robot_messages_mean"] > rows[0]["robot_messages_mean"]


def test_small_eval_is_in_the_store(small_eval):
    db, rows = small_eval
    with Store(db) as store:
        trials = store.trials()
        assert len(trials) == 4 and {t.status for t in trials} == {"finished"}
        assert {t.mode for t in trials} == {"passive", "superactive"}
        assert len({t.participant for t in trials}) == 2
        for t in trials:
            assert t.ticks_done == t.ticks_planned == 40  # 10 s of 0.25 s ticks
            assert t.settings["extra"]["eval"]["params"]  # the sim participant's parameters
            assert isinstance(store.metrics(t.id)[ev.READING_TICKS], int)
            assert store.survey_answers(trial_id=t.id) == []  # metrics are not answers
            assert len(store.ticks(t.id)) == 40
    means = {r["mode"]: r["score_mean"] for r in rows}
    metrics = ev.trial_metrics(db)
    for mode, mean in means.items():
        scores = [m.score for m in metrics if m.mode == mode]
        assert mean == pytest.approx(sum(scores) / len(scores), abs=1e-3)


def test_rerun_skips_finished_trials_and_is_fast(small_eval):
    db, rows = small_eval
    started = time.perf_counter()
    result = runner.invoke(make_app(), [*SMALL, "--db", str(db), "--json"])
    took = time.perf_counter() - started
    assert result.exit_code == 0, result.output
    assert "0 run, 4 already in the store" in result.stderr
    assert json.loads(result.stdout) == rows
    with Store(db) as store:
        assert len(store.trials()) == 4
    assert took < 5


def test_eval_by_subprocess_table_and_json(tmp_path):
    db = tmp_path / "sub.db"
    cmd = [sys.executable, "-m", "hrtml_core.cli", "eval", "--layouts", "easy", "--modes",
           "inactive", "--humans", "follower", "--participants", "2", "--seconds", "10",
           "--workers", "2", "--db", str(db)]
    done = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "easy" in done.stdout and "inactive" in done.stdout and "follower" in done.stdout
    assert "2 trials: 2 run" in done.stderr
    again = subprocess.run([*cmd, "--json", "--quiet"], check=False, capture_output=True,
                           text=True, timeout=120)
    assert again.returncode == 0 and again.stderr == ""
    rows = json.loads(again.stdout)
    assert len(rows) == 1 and rows[0]["human"] == "follower" and rows[0]["trials"] == 2
    assert rows[0]["robot_messages_mean"] == 0  # inactive: no language at all


def test_order_is_seeded_reproducible_and_differs_between_participants(pm):
    people = ev.participants(3, "follower", seed=5, pm=pm)
    layouts, modes = ev.DEFAULT_LAYOUTS, ("inactive", "passive", "active", "superactive")
    orders = [ev.trial_order(p, layouts, modes, seed=5) for p in people]
    assert orders == [ev.trial_order(p, layouts, modes, seed=5) for p in people]
    assert all(sorted(o) == sorted(orders[0]) and len(o) == 12 for o in orders)
    assert len({tuple(o) for o in orders}) == 3  # each participant their own order
    assert orders[0] != ev.trial_order(people[0], layouts, modes, seed=6)
    plan = ev.plan_trials(layouts, modes, people, seed=5, seconds=10)
    assert plan == ev.plan_trials(layouts, modes, people, seed=5, seconds=10)
    first = [s for s in plan if s.participant == people[0].id]
    assert [(s.layout, s.mode) for s in first] == orders[0]
    assert [s.order for s in first] == list(range(12))
    assert len({s.key for s in plan}) == len(plan) == 36


def test_stored_order_matches_the_plan(small_eval, pm):
    db, _ = small_eval
    people = ev.participants(2, "sim", seed=0, pm=pm)
    plan = ev.plan_trials(["easy"], ["passive", "superactive"], people, seed=0, seconds=10)
    with Store(db) as store:
        for spec in plan:
            trial = store.trial(store.find_finished(spec.key))
            assert trial.settings["extra"]["eval"]["order"] == spec.order
            assert trial.participant == spec.participant and trial.seed == spec.seed


def test_defaults_skip_unregistered_modes_but_explicit_ones_fail(tmp_path, pm):
    kept, skipped = ev.check_names(["easy"], ["passive", "no-such-mode"], "sim", "rules",
                                   "greedy-dfs", pm=pm, skip_missing_modes=True)
    assert kept == ["passive"] and skipped == ["no-such-mode"]
    assert "adaptive" in ev.DEFAULT_MODES
    result = runner.invoke(make_app(), [*SMALL, "--modes", "passive,no-such-mode",
                                        "--db", str(tmp_path / "x.db")])
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "no-such-mode" in result.stderr
    assert not (tmp_path / "x.db").exists()


@pytest.mark.parametrize("args, needle", [
    (["--layouts", "nowhere"], "nowhere"),
    (["--humans", "nobody"], "nobody"),
    (["--llm", "nothing"], "nothing"),
    (["--seconds", "-1"], "--seconds"),
])
def test_bad_options_are_one_line_errors(tmp_path, args, needle):
    result = runner.invoke(make_app(), [*SMALL, *args, "--db", str(tmp_path / "x.db")])
    assert result.exit_code == 2, result.output
    assert needle in result.stderr and result.stderr.count("\n") == 1


def test_mode_share_and_timeline_from_mode_switches(tmp_path):
    db = tmp_path / "adaptive.db"
    with Store(db) as store:
        trial = store.start_trial(TrialInfo(layout="easy", mode="adaptive", backend="rules",
                                            planner="greedy-dfs", human="sim", seed=0,
                                            seconds=25, ticks_planned=100))
        for tick in range(100):
            switches = {20: [ModeSwitchRow(from_mode="passive", to_mode="active")],
                        70: [ModeSwitchRow(from_mode="active", to_mode="superactive")]}
            store.record_tick(trial, TickRecord(tick=tick, robot_action="stay",
                                                human_action="stay",
                                                mode_switches=switches.get(tick, [])))
        store.finish_trial(trial, 0, 0)
    (m,) = ev.trial_metrics(db)
    assert m.timeline == [(0, 20, "passive"), (20, 70, "active"), (70, 100, "superactive")]
    assert m.mode_share == {"passive": 0.2, "active": 0.5, "superactive": 0.3}
    assert m.reading_ticks is None and m.simulated
    (row,) = ev.summarize([m])
    assert row["mode_share"] == {"passive": 0.2, "active": 0.5, "superactive": 0.3}


def test_crashed_trials_are_run_again(tmp_path, pm):
    db = tmp_path / "crash.db"
    people = ev.participants(1, "follower", seed=0, pm=pm)
    (spec,) = ev.plan_trials(["easy"], ["passive"], people, seconds=5)
    with Store(db) as store:
        dead = store.start_trial(TrialInfo(layout="easy", mode="passive", backend="rules",
                                           planner="greedy-dfs", human="follower",
                                           participant=spec.participant, seed=spec.seed,
                                           seconds=5, ticks_planned=20))
    with Store(db) as store:  # as if its writer had died: another host's pid
        store._conn.execute("UPDATE trials SET writer = 'elsewhere:1:x' WHERE id = ?", (dead,))
    run = ev.run_eval([spec], db, pm=built_in_pm(), workers=1)
    assert run.crashed_marked == [dead] and run.ran == 1 and run.trial_ids != [dead]
    with Store(db) as store:
        assert [t.status for t in store.trials()] == ["crashed", "finished"]


def test_a_layout_file_is_stored_by_name_and_resumes(tmp_path):
    text = (Path(hrtml_core.__file__).parent / "layouts" / "easy.toml").read_text()
    path = tmp_path / "mine.toml"
    path.write_text(text.replace('name = "easy"', 'name = "my-easy"', 1))
    db = tmp_path / "file.db"
    args = ["eval", "--layouts", str(path), "--modes", "passive", "--humans", "greedy",
            "--participants", "1", "--seconds", "5", "--workers", "1", "--db", str(db),
            "--json"]
    first = runner.invoke(make_app(), args)
    assert first.exit_code == 0, first.output
    assert json.loads(first.stdout)[0]["layout"] == "my-easy"
    second = runner.invoke(make_app(), args)
    assert "0 run, 1 already in the store" in second.stderr
    with Store(db) as store:
        assert [t.layout for t in store.trials()] == ["my-easy"]


def test_the_population_comes_from_the_human_model_registry():
    from hrtml_core.framework.humans import population_sampler
    models = built_in_pm().registry("human_model")
    sampler = population_sampler(models.get("sim"))
    assert sampler is not None and population_sampler(models.get("greedy")) is None
    people = ev.participants(3, "sim", seed=4, pm=built_in_pm())
    assert [(p.id, p.model, p.params) for p in people] == \
        [(s.id, s.model, s.params) for s in sampler(3, 4)]
    assert [p.id for p in ev.participants(2, "greedy", seed=4, pm=built_in_pm())] == \
        ["P01", "P02"]


def test_the_core_never_imports_a_plugin_module():
    import ast

    root = Path(hrtml_core.__file__).parent
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.split(".")[0] == "hrtml_plugins" for n in names), path


def test_the_eval_sink_is_a_trial_sink(tmp_path):
    from hrtml_core.framework.sink import TrialSink

    (spec,) = ev.plan_trials(["easy"], ["passive"], ev.participants(1, "greedy", seed=0, pm=built_in_pm()),
                             seconds=5)
    with Store(tmp_path / "s.db") as store:
        assert isinstance(ev.EvalSink(store, spec, human=None), TrialSink)
