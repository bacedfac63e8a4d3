"""`hrtml calibrate`: the study's figures as data, the loss, the fit, the command on a tiny
budget; `hrtml eval --population` and the paired adaptive-vs-best table."""

from __future__ import annotations

import json

import pytest
from helpers import built_in_pm
from typer.testing import CliRunner

from hrtml_core import evaluation as ev
from hrtml_core.cli import make_app
from hrtml_core.evaluation import calibrate as cal
from hrtml_core.evaluation.metrics import TrialMetrics, t975
from hrtml_core.evaluation.population import (
    PopulationError,
    PopulationSpec,
    load_population,
    save_population,
)

runner = CliRunner()


def test_the_papers_figures_ship_as_data_with_their_sections():
    targets = cal.load_targets()
    assert targets.means == {"easy": 53.6, "medium": 30.6, "hard": 27.3}
    assert targets.ratios()["medium/easy"] == pytest.approx(0.571, abs=1e-3)
    assert targets.ratios()["hard/easy"] == pytest.approx(0.509, abs=1e-3)
    assert all(targets.sections.values())
    assert targets.design["participants"] == 16 and targets.design["seconds"] == 60


def paper_like(easy=(40.0, 70.0, 55.0, 50.0), medium=(28.0, 20.0, 34.0, 40.4),
               hard=(20.0, 20.0, 36.0, 33.2)) -> cal.Scores:
    return {(lay, m): [v] for lay, row in (("easy", easy), ("medium", medium), ("hard", hard))
            for m, v in zip(cal.AGENTS, row, strict=True)}


def test_figures_and_loss_reward_the_papers_pattern():
    targets = cal.load_targets()
    good = cal.figures(paper_like(), targets)
    assert all(good.holds().values())
    assert good.means["easy"] == pytest.approx(53.75)
    flat = cal.figures(paper_like(easy=(54.0,) * 4, medium=(30.0,) * 4, hard=(27.0,) * 4),
                       targets)
    assert not any(flat.holds().values())
    assert cal.loss(good, targets) < cal.loss(flat, targets)
    rows = cal.table(targets, good, flat)
    assert rows[0][:2] == ("mean easy", "53.6") and any("NO" in r[3] for r in rows)


def test_the_logs_still_share_is_a_target_in_the_loss():
    targets = cal.load_targets()
    assert targets.still == {"easy": 0.59, "medium": 0.46, "hard": 0.36}
    assert "game logs" in targets.sections["still hard"]
    like_people = {k: [targets.still[k[0]]] for k in paper_like()}
    frozen = {k: [0.9] for k in paper_like()}
    good = cal.figures(paper_like(), targets, like_people)
    stiff = cal.figures(paper_like(), targets, frozen)
    assert good.still == pytest.approx(targets.still) and stiff.still["hard"] == 0.9
    assert cal.loss(good, targets) < cal.loss(stiff, targets)
    assert cal.figures(paper_like(), targets).still == {}  # a model that does not report it
    rows = {r[0]: r for r in cal.table(targets, good, None)}
    assert rows["still share hard"][1:3] == ("0.36", "0.36")


def test_the_fit_moves_only_its_knobs_and_lowers_the_loss():
    targets = cal.load_targets()
    start = PopulationSpec.model_validate({"params": {
        "skill": {"beta": {"mean": 0.9, "concentration": 5}}, "pace": {"fixed": 0.5}}})

    def evaluate(spec: PopulationSpec) -> cal.Figures:
        k = 1 - spec.value("skill", "mean")  # a stand-in model: lower skill, paper-like
        return cal.figures({key: [v[0] * (0.3 + k)] for key, v in paper_like().items()},
                           targets)

    knob = cal.Knob("skill", "mean", 0.05, 0.95)
    result = cal.fit(start, [knob], evaluate, targets, budget=12)
    assert len(result.history) <= 12
    assert result.spec.value("skill", "mean") < 0.9
    assert result.loss < result.history[0].loss
    assert result.spec.value("pace", "fixed") == 0.5
    with pytest.raises(ValueError, match="no param"):
        cal.parse_knobs("charm.mean", start)


def test_calibrate_runs_on_a_tiny_budget(tmp_path):
    out = tmp_path / "fitted.json"
    result = runner.invoke(make_app(), [
        "calibrate", "--budget", "2", "--participants", "1", "--validate-participants", "1",
        "--seconds", "3", "--knobs", "pace.median", "--workers", "1", "--out", str(out),
        "--quiet"])
    assert result.exit_code == 0, result.output
    assert "mean easy" in result.stdout and "53.6" in result.stdout
    fitted = load_population(out)
    assert fitted.fit is not None and fitted.fit["evaluations"] <= 2
    assert fitted.fit["llm"] == "degraded:rules" and fitted.fit["seed"] == 0
    assert {r["figure"] for r in fitted.fit["table"]} >= {"mean easy", "ratio hard/easy",
                                                         "still share hard"}
    still = {r["figure"]: r["fit"] for r in fitted.fit["table"]}["still share easy"]
    assert 0 <= float(still) <= 1  # the sim reports how still it stood


def test_population_files_are_checked_and_used_by_eval(tmp_path):
    with pytest.raises(PopulationError, match="does not exist"):
        load_population(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text('{"params": {"skill": {"beta": {"mean": 2}}}}')
    with pytest.raises(PopulationError, match="skill"):
        load_population(tmp_path / "bad.json")
    spec = PopulationSpec.model_validate({"model": "sim", "params": {
        "skill": {"fixed": 0.99}, "initiative": {"fixed": 0.0}}})
    path = tmp_path / "pop.json"
    save_population(spec, path)
    people = ev.participants(2, "greedy", seed=1, pm=built_in_pm(), population=path)
    assert [p.params for p in people] == [{"initiative": 0.0, "skill": 0.99}] * 2
    assert all(p.model == "sim" for p in people)
    result = runner.invoke(make_app(), [
        "eval", "--layouts", "easy", "--modes", "passive,adaptive", "--participants", "2",
        "--seconds", "5", "--workers", "1", "--population", str(path),
        "--db", str(tmp_path / "e.db"), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "adaptive - best fixed mode" in result.stdout and "passive" in result.stdout
    bad = runner.invoke(make_app(), ["eval", "--population", str(tmp_path / "none.json"),
                                     "--db", str(tmp_path / "f.db")])
    assert bad.exit_code == 2 and "does not exist" in bad.output


def metric(layout: str, mode: str, participant: str, score: int) -> TrialMetrics:
    return TrialMetrics(id=hash((layout, mode, participant)) % 10**6, layout=layout, mode=mode,
                        human="sim", participant=participant, seed=0, status="finished",
                        score=score, soups=0,
                        robot_messages=0, human_messages=0, fallbacks=0, ticks=240,
                        reading_ticks=None)


def test_paired_comparison_against_the_best_fixed_mode():
    data = [metric("easy", m, f"p{i}", s + i) for i in range(4) for m, s in
            (("inactive", 10), ("passive", 30), ("active", 20), ("adaptive", 35))]
    data += [metric("easy", "adaptive", "p9", 99)]  # unpaired: left out
    (row,) = ev.paired_comparison(data)
    assert row["best_fixed"] == "passive" and row["pairs"] == 4
    assert row["diff_mean"] == 5 and row["ci_low"] == row["ci_high"] == 5
    noisy = [metric("hard", m, f"p{i}", s + (i % 2) * (10 if m == "adaptive" else 0))
             for i in range(6) for m, s in (("active", 20), ("adaptive", 20))]
    (hard,) = ev.paired_comparison(noisy)
    assert hard["ci_low"] < hard["diff_mean"] == 5 < hard["ci_high"]
    assert t975(15) == pytest.approx(2.131) and 1.96 < t975(100) < 2.0
    assert json.dumps(hard)
