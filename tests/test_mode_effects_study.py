"""`bench/mode_effects.py --study`: the view the issue's targets are stated in.

Researchers read the orderings, the ratios to easy and adaptive against the best fixed
mode from it, so its arithmetic is checked on constructed scores.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from hrtml_core.evaluation.metrics import TrialMetrics

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("mode_effects", ROOT / "bench" / "mode_effects.py")
assert _spec is not None and _spec.loader is not None
mode_effects = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mode_effects)

# Per layout x mode, the scores of two participants a and b.
SCORES = {
    "easy": {"inactive": (40, 40), "passive": (80, 80), "active": (60, 60),
             "superactive": (60, 60), "adaptive": (80, 100)},
    "medium": {"inactive": (20, 20), "passive": (20, 20), "active": (30, 30),
               "superactive": (40, 40), "adaptive": (40, 20)},
    "hard": {"inactive": (10, 10), "passive": (10, 10), "active": (30, 30),
             "superactive": (20, 20), "adaptive": (30, 30)},
}


def trials() -> list[TrialMetrics]:
    out = []
    for layout, modes in SCORES.items():
        for mode, scores in modes.items():
            for who, score in zip(("a", "b"), scores, strict=True):
                out.append(TrialMetrics(
                    id=len(out) + 1, layout=layout, mode=mode, human="sim", participant=who,
                    seed=0, status="finished", score=score, soups=score // 20, ticks=240,
                    robot_messages=0, human_messages=0, fallbacks=0, reading_ticks=0))
    return out


def test_means_ratios_and_orderings_are_over_the_four_fixed_modes():
    view = mode_effects.study(trials())
    assert view["means"] == {"easy": 60.0, "medium": 27.5, "hard": 17.5}  # adaptive left out
    assert view["ratios"]["medium/easy"] == pytest.approx(27.5 / 60)
    margins = dict(view["orderings"])
    assert margins["easy: passive best (margin)"] == 20  # 80 against active's 60
    assert margins["easy: inactive lowest (margin)"] == 20
    assert margins["medium: superactive / passive"] == 2.0
    assert margins["hard: active > superactive (margin)"] == 10


def test_adaptive_is_paired_with_the_best_fixed_mode_per_layout():
    rows = {r["layout"]: r for r in mode_effects.study(trials())["adaptive"]}
    assert rows["easy"]["best_fixed"] == "passive" and rows["easy"]["diff_mean"] == 10
    assert rows["medium"]["best_fixed"] == "superactive" and rows["medium"]["diff_mean"] == -10
    assert rows["hard"]["diff_mean"] == 0 and rows["hard"]["ci_low"] == 0  # an exact tie


def test_a_store_without_the_full_design_is_a_one_line_error(tmp_path):
    missing = [t for t in trials() if t.layout != "hard"]
    with pytest.raises(ValueError, match="every fixed mode"):
        mode_effects.study(missing)
    bad = tmp_path / "not-a-store.db"
    bad.write_text("hello")
    run = subprocess.run([sys.executable, "bench/mode_effects.py", "--study", str(bad)],
                         check=False, capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 2 and run.stderr.startswith("error:")
    assert len(run.stderr.strip().splitlines()) == 1
