"""The envs' transitions are the kitchen's: Overcooked-AI's golden trajectories through `step`.

Every golden trajectory (tests/data/golden/) is replayed through the ParallelEnv: each
state must equal Overcooked-AI's, each sparse reward too, and, against the data recorded
from Overcooked-AI 1.1.0 by bench/record_env_golden.py (tests/data/golden_env/), each
chef's shaped reward and both chefs' lossless encodings.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from hrtml_plugins.envs.encoding import LOSSLESS_LAYERS
from hrtml_plugins.envs.game import ACTION_INDEX
from hrtml_plugins.envs.parallel import KitchenParallelEnv

from hrtml_core.compat.overcooked_ai import to_overcooked_dict
from hrtml_core.kitchen.layout_overcooked import parse_overcooked

DATA = Path(__file__).parent / "data"
GOLDEN = sorted((DATA / "golden").glob("*.json"))


def _lists(value):
    return json.loads(json.dumps(value))


def _planes(cells, shape) -> np.ndarray:
    out = np.zeros(shape, dtype=np.float32)
    for x, y, c, v in cells:
        out[x, y, c] = v
    return out


def test_every_golden_trajectory_has_env_data() -> None:
    assert len(GOLDEN) >= 7 and any(p.stem.startswith("tutorial_1") for p in GOLDEN)
    for path in GOLDEN:
        assert (DATA / "golden_env" / path.name).is_file(), path.name


@pytest.mark.parametrize("path", GOLDEN, ids=[p.stem for p in GOLDEN])
@pytest.mark.parametrize("reward", ["sparse", "shaped"])
def test_golden_trajectory_through_step(path: Path, reward: str) -> None:
    record = json.loads(path.read_text())
    extra = json.loads((DATA / "golden_env" / path.name).read_text())
    layout = parse_overcooked(record["layout_file"], f"{record['layout']}.layout",
                              record["layout"])
    env = KitchenParallelEnv(layout=layout, horizon=extra["horizon"], reward=reward)
    obs, _ = env.reset(seed=0)
    chef = {agent: env.layout.seats.index(agent) for agent in env.possible_agents}
    assert _lists(to_overcooked_dict(env.kitchen_state)) == record["start_state"]
    shape = tuple(extra["shape"])
    assert obs["human"].shape == shape
    problems = []

    def check_planes(t: int, observations) -> None:
        for agent, planes in observations.items():
            want = _planes(extra["encodings"][str(t)][chef[agent]], shape)
            if not np.array_equal(planes, want):
                layer = int(np.argwhere(planes != want)[0][2])
                problems.append((t, agent, "encoding", LOSSLESS_LAYERS[layer]))

    check_planes(0, obs)
    for t, step in enumerate(record["steps"], start=1):
        joint = step["joint_action"]
        actions = {a: ACTION_INDEX[joint[chef[a]]] for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        if _lists(to_overcooked_dict(env.kitchen_state)) != step["state"]:
            problems.append((t, "state"))
        shaped = extra["shaped_by_agent"][t - 1]
        for agent in rewards:
            i = chef[agent]
            want = step["sparse_reward"] + (shaped[i] if reward == "shaped" else 0)
            if rewards[agent] != want or infos[agent]["shaped_reward"] != shaped[i]:
                problems.append((t, agent, "reward", rewards[agent], want))
        if str(t) in extra["encodings"]:
            check_planes(t, obs)
        assert not any(terms.values())
        assert all(truncs.values()) == (t == extra["horizon"])
    assert not problems, f"{len(problems)} differences, first: {problems[:3]}"
    assert env.agents == []
