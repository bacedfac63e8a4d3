"""`hrtml report` on study data: preferences, ratings with SE bars, Pearson r; no mixing."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("matplotlib")

from hrtml_core.report import write_report
from hrtml_core.report_study import mean_se, pearson, split_sources
from hrtml_core.store import Store, TickRecord, TrialInfo


def _trial(store, layout, mode, human, participant, score):
    tid = store.start_trial(TrialInfo(layout=layout, mode=mode, backend="rules",
                                      planner="greedy-dfs", human=human, seed=0, seconds=1,
                                      ticks_planned=1, participant=participant))
    store.record_tick(tid, TickRecord(tick=0, robot_action="stay", human_action="stay",
                                      score=score))
    store.finish_trial(tid, score, 0)
    return tid


def test_pearson_matches_known_values():
    r, p = pearson([1, 2, 3, 4, 5], [2, 4, 5, 4, 5])
    assert math.isclose(r, 0.7745966, rel_tol=1e-6)
    assert math.isclose(p, 0.1240, abs_tol=5e-4)  # scipy.stats.pearsonr gives 0.12402
    r, p = pearson(list(range(10)), [x * 2 + (x % 3) for x in range(10)])
    assert r > 0.98 and p < 1e-6
    assert pearson([1, 2], [1, 2]) is None and pearson([1, 1, 1], [1, 2, 3]) is None
    assert mean_se([2, 4]) == (3.0, 1.0)


def test_report_of_a_study_with_simulations_beside_it(tmp_path):
    db = tmp_path / "s.db"
    with Store(db) as store:
        for k, person in enumerate(("P1", "P2", "P3")):
            for layout in ("easy", "hard"):
                for j, mode in enumerate(("passive", "active")):
                    tid = _trial(store, layout, mode, "person", person, 50 * j + k)
                    for q, v in (("satisfaction", 3 + j + k % 2), ("engagement", 2 + j + k),
                                 ("trust", 4), ("intelligence", 5 - j)):
                        store.add_survey_answer(person, q, v, trial_id=tid)
                store.add_survey_answer(person, f"preferred:{layout}",
                                        "active" if k else "passive")
        for mode in ("passive", "active"):
            _trial(store, "easy", mode, "greedy", "sim-1", 10)
    report = write_report(db, tmp_path / "out")
    names = {f.name for f in report.files}
    assert {"scores_people.png", "scores_simulated.png", "messages_people.png",
            "preferred.png", "ratings_people.png",
            "satisfaction_engagement_people.png"} <= names
    assert "scores.png" not in names  # never one panel for both
    readme = (tmp_path / "out" / "README.txt").read_text()
    assert "r = " in readme and "people" in readme
    for f in report.files:
        if f.suffix == ".png":
            assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_split_sources_keeps_a_single_source_whole():
    class M:
        def __init__(self, simulated):
            self.simulated = simulated

    assert [s[0] for s in split_sources([M(True), M(True)])] == [""]
    assert [s[0] for s in split_sources([M(True), M(False)])] == ["_people", "_simulated"]
