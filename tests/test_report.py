"""`hrtml report`: PNG plots, trials.csv and README.txt from any store."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import built_in_pm
from typer.testing import CliRunner

from hrtml_core import evaluation as ev
from hrtml_core.cli import make_app
from hrtml_core.plugins import get_plugin_manager
from hrtml_core.report import ReportError, write_report
from hrtml_core.store import MessageRow, ModeSwitchRow, Store, TickRecord, TrialInfo

runner = CliRunner()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def eval_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tests' small eval (easy, passive and superactive, 2 sim participants, 10 s)."""
    db = tmp_path_factory.mktemp("report") / "eval.db"
    pm = get_plugin_manager(load_entry_points=False)
    people = ev.participants(2, "sim", seed=0, pm=pm)
    plan = ev.plan_trials(["easy"], ["passive", "superactive"], people, seconds=10)
    run = ev.run_eval(plan, db, pm=built_in_pm(), workers=2)
    assert run.ran == 4 and not run.failed
    return db


def _people_db(path: Path) -> Path:
    """A store as a study with people would leave it: human 'browser', an adaptive trial."""
    with Store(path) as store:
        for mode, score in (("passive", 53), ("adaptive", 106), ("adaptive", 0)):
            trial = store.start_trial(TrialInfo(
                layout="medium", mode=mode, backend="rules", planner="greedy-dfs",
                human="browser", seed=1, seconds=5, ticks_planned=20, participant="P07",
                extra={"tick_seconds": 0.25}))
            for tick in range(20):
                switch = ([ModeSwitchRow(from_mode="passive", to_mode="superactive")]
                          if mode == "adaptive" and tick == 8 else [])
                say = [MessageRow(sender="robot", kind="reply", text="ok")] if tick == 3 else []
                store.record_tick(trial, TickRecord(tick=tick, robot_action="stay",
                                                    human_action="stay", score=score,
                                                    mode_switches=switch, messages=say))
            store.finish_trial(trial, score, score // 53)
        store.start_trial(TrialInfo(layout="medium", mode="passive", backend="rules",
                                    planner="greedy-dfs", human="browser", seed=2,
                                    seconds=5, ticks_planned=20))  # unfinished: left out
    return path


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 8_000


def test_report_of_an_eval_writes_pngs_csv_and_readme(eval_db, tmp_path):
    out = tmp_path / "out"
    result = runner.invoke(make_app(), ["report", str(eval_db), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert str(out) in result.stdout and "simulated" in result.stdout
    for name in ("scores.png", "messages.png", "reading_time.png"):
        assert _is_png(out / name), name
    with (out / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == list(ev.CSV_COLUMNS)
    with Store(eval_db) as store:
        trials = store.trials()
        assert sorted(int(r["id"]) for r in rows) == [t.id for t in trials]
        by_id = {int(r["id"]): r for r in rows}
        for t in trials:
            row = by_id[t.id]
            assert (row["layout"], row["mode"], row["participant"]) == (
                t.layout, t.mode, t.participant)
            assert int(row["score"]) == t.score and int(row["soups"]) == t.soups
            robot = sum(m.sender == "robot" for m in store.messages(t.id))
            assert int(row["robot_messages"]) == robot
            assert row["reading_ticks"] != ""  # the eval recorded it
    readme = (out / "README.txt").read_text()
    assert "SIMULATIONS" in readme and "models: sim" in readme


def test_report_of_people_with_mode_switches(tmp_path):
    db = _people_db(tmp_path / "study.db")
    report = write_report(db, tmp_path / "rep")
    names = {f.name for f in report.files}
    assert {"scores.png", "messages.png", "adaptive_timeline.png", "trials.csv",
            "README.txt"} <= names
    assert "reading_time.png" not in names  # people do not report reading time
    assert any("reading" in n for n in report.notes)
    assert _is_png(tmp_path / "rep" / "adaptive_timeline.png")
    assert report.trials == 3 and report.source == "people (human: browser)"
    readme = (tmp_path / "rep" / "README.txt").read_text()
    assert "played by people" in readme and "SIMULATIONS" not in readme
    with (tmp_path / "rep" / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 3 and {r["reading_ticks"] for r in rows} == {""}
    assert [r["robot_messages"] for r in rows] == ["1", "1", "1"]
    metrics = {m.id: m for m in ev.trial_metrics(db)}
    assert metrics[2].timeline == [(0, 8, "passive"), (8, 20, "superactive")]


def test_no_mode_switches_skips_the_timeline_with_a_note(eval_db, tmp_path):
    result = runner.invoke(make_app(), ["report", str(eval_db), "--out", str(tmp_path)])
    assert result.exit_code == 0
    assert not (tmp_path / "adaptive_timeline.png").exists()
    assert "note: no trial switched feedback mode" in result.stdout
    assert "adaptive_timeline.png not written" in (tmp_path / "README.txt").read_text()


@pytest.mark.parametrize("make", [
    lambda d: d / "missing.db",
    lambda d: (d / "text.db").write_text("not a database at all, no sir\n" * 40) and d / "text.db",
    lambda d: d,
])
def test_bad_store_is_a_one_line_error_exit_2(tmp_path, make):
    path = make(tmp_path)
    result = runner.invoke(make_app(), ["report", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_bad_store_via_the_console_script(tmp_path):
    done = subprocess.run([sys.executable, "-m", "hrtml_core.cli", "report",
                           str(tmp_path / "nope.db")], check=False, capture_output=True,
                          text=True,
                          timeout=60)
    assert done.returncode == 2
    assert done.stderr.startswith("error: no store at") and done.stderr.count("\n") == 1


def test_empty_store_is_an_error(tmp_path):
    Store(tmp_path / "empty.db").close()
    with pytest.raises(ReportError, match="no finished trials"):
        write_report(tmp_path / "empty.db")


def test_missing_matplotlib_names_the_extra(eval_db, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    with pytest.raises(ReportError, match=r"pip install 'hrtml\[report\]'"):
        write_report(eval_db, tmp_path)


def test_help_does_not_import_matplotlib():
    code = ("import sys; from hrtml_core.cli import make_app; make_app(); "
            "print('matplotlib' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True,
                          text=True,
                          timeout=60)
    assert done.stdout.strip() == "False"


class KeptFigures:
    """pyplot, except that closed figures are kept for the test to look at."""

    def __init__(self) -> None:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt

        self.plt = plt
        self.figures: list = []

    def __getattr__(self, name):
        return getattr(self.plt, name)

    def close(self, fig) -> None:
        self.figures.append(fig)


def _texts(ax) -> list[str]:
    return [t.get_text() for t in ax.texts]


def test_every_panel_has_a_y_label_and_an_empty_one_says_no_data(tmp_path, monkeypatch):
    """Reading time exists for one layout only (people report none): that panel says "no
    data"; every panel of a row has its y label; an all-zero panel keeps a scale."""
    pytest.importorskip("matplotlib")
    from hrtml_core import report
    from hrtml_core.evaluation.metrics import trial_metrics

    db = _people_db(tmp_path / "people.db")
    with Store(db) as store:  # plus a simulated trial on another layout, with reading time
        trial = store.start_trial(TrialInfo(
            layout="easy", mode="passive", backend="rules", planner="greedy-dfs",
            human="greedy", seed=1, seconds=5, ticks_planned=4))
        for tick in range(4):
            store.record_tick(trial, TickRecord(tick=tick, robot_action="stay",
                                                human_action="stay"))
        store.record_metrics(trial, {"reading_ticks": 3})
        store.finish_trial(trial, 0, 0)
    metrics = trial_metrics(str(db), simulated=frozenset({"greedy"}))
    kept = KeptFigures()
    report._box_figure(kept, metrics, lambda m: m.reading_ticks, "ticks lost reading",
                       "t", "s", tmp_path / "r.png")
    report._box_figure(kept, metrics, lambda m: m.score, "score", "t", "s",
                       tmp_path / "s.png")
    reading, scores = kept.figures
    by_title = {ax.get_title(): ax for ax in reading.axes}
    assert set(by_title) == {"easy", "medium"}
    assert all(ax.get_ylabel() == "ticks lost reading" for ax in reading.axes)
    assert _texts(by_title["medium"]) == ["no data"]  # people: no reading time
    assert _texts(by_title["easy"]) == []
    easy_scores = {ax.get_title(): ax for ax in scores.axes}["easy"]
    assert easy_scores.get_ylim() == (0.0, 1.0)  # all zero: the box is on a visible scale
    assert all(ax.get_ylabel() == "score" for ax in scores.axes)


def test_the_timeline_says_how_its_trials_were_chosen(tmp_path):
    pytest.importorskip("matplotlib")
    db = _people_db(tmp_path / "people.db")
    rep = write_report(db, tmp_path / "out")
    assert rep.timeline.startswith("2 of the 2 trials that switched mode: those that "
                                   "switched most")
    readme = (tmp_path / "out" / "README.txt").read_text()
    assert f"adaptive_timeline.png: the mode in force over time in {rep.timeline}" in readme


def test_a_timeline_of_adaptive_trials_that_only_started_says_so(tmp_path):
    """An adaptive trial stores its start as a switch (adaptive -> its level): the
    timeline must not call a trial that kept one level all along one that switched."""
    pytest.importorskip("matplotlib")
    db = tmp_path / "started.db"
    with Store(db) as store:
        trial = store.start_trial(TrialInfo(
            layout="easy", mode="adaptive", backend="rules", planner="greedy-dfs",
            human="browser", seed=1, seconds=5, ticks_planned=20, participant="P01",
            extra={"tick_seconds": 0.25}))
        for tick in range(20):
            start = [ModeSwitchRow(from_mode="adaptive", to_mode="superactive")] \
                if tick == 0 else []
            store.record_tick(trial, TickRecord(tick=tick, robot_action="stay",
                                                human_action="stay", mode_switches=start))
        store.finish_trial(trial, 0, 0)
    rep = write_report(db, tmp_path / "out")
    assert rep.timeline == "1 of the 1 adaptive trials (none switched after its start), " \
                           "up to 8 per layout"
