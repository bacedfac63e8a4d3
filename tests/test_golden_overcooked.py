"""Replays trajectories recorded from Overcooked-AI 1.1.0: every state and reward must match.

The files in tests/data/golden/ are copies of shared/golden/overcooked-ai/ (see its README).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hrtml_core.compat.overcooked_ai import load_layout, to_overcooked_dict

GOLDEN = sorted((Path(__file__).parent / "data" / "golden").glob("*.json"))


def _lists(value):
    """JSON gives lists where Python gives tuples: compare in JSON's terms."""
    return json.loads(json.dumps(value))


def test_golden_files_present():
    assert len(GOLDEN) >= 6


@pytest.mark.parametrize("path", GOLDEN, ids=[p.stem for p in GOLDEN])
def test_replay_matches_overcooked_ai(path: Path):
    record = json.loads(path.read_text())
    kitchen = load_layout(record["layout_file"], name=record["layout"])
    state = kitchen.reset()
    assert _lists(to_overcooked_dict(state)) == record["start_state"]
    divergences = []
    total = 0
    for step in record["steps"]:
        result = kitchen.step(tuple(step["joint_action"]))
        total += result.reward
        got = _lists(to_overcooked_dict(result.state))
        if got != step["state"] or result.reward != step["sparse_reward"]:
            divergences.append((step["t"], step["joint_action"], got, step["state"]))
    assert not divergences, f"{len(divergences)} divergences, first: {divergences[0]}"
    assert total == record["total_sparse_reward"]
