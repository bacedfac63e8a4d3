"""The envs pass their own API tests on every built-in layout; seeding, rewards, render, errors."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

import gymnasium
from gymnasium.utils.env_checker import check_env
from hrtml_plugins.envs import KitchenGymEnv, KitchenParallelEnv
from hrtml_plugins.envs.encoding import LOSSLESS_LAYERS
from hrtml_plugins.envs.game import ACTION_INDEX, EnvError
from hrtml_plugins.envs.single import ENV_ID
from pettingzoo.test import parallel_api_test, parallel_seed_test

from hrtml_core.kitchen import builtin_layout_names
from hrtml_core.kitchen.actions import LEFT, RIGHT, UP
from hrtml_core.kitchen.render import render_state
from hrtml_core.kitchen.state import Chef, Soup

LAYOUTS = builtin_layout_names()
DATA = Path(__file__).parent / "data"
TUTORIAL_1 = str(DATA / "tutorial_1.layout")


@pytest.fixture(autouse=True)
def _strict_warnings():
    """The API tests only warn about some problems: make every warning fail the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.mark.parametrize("name", LAYOUTS)
def test_parallel_api_test_passes(name: str) -> None:
    env = KitchenParallelEnv(layout=name)
    parallel_api_test(env, num_cycles=1000)
    obs, _ = env.reset(seed=1)
    steps = 0
    while env.agents:
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o), (agent, steps)
        obs, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
        steps += 1
    assert steps == env.layout.trial.ticks


@pytest.mark.parametrize("name", LAYOUTS)
def test_gymnasium_check_env_passes(name: str) -> None:
    env = gymnasium.make(ENV_ID, layout=name)
    check_env(env.unwrapped)
    assert env.unwrapped.learner == "human"  # the partner is the HRT-ML robot
    env.close()


@pytest.mark.parametrize("kw", [
    {"partner": "greedy"}, {"partner": "sim"}, {"partner": "random", "learner": "robot"},
    {"partner": "stay", "obs": "featurized", "reward": "shaped"},
    {"partner": "robot", "mode": "active", "obs": "featurized"},
])
def test_check_env_with_other_partners_and_observations(kw: dict) -> None:
    env = gymnasium.make(ENV_ID, layout="cramped_room", **kw)
    check_env(env.unwrapped)
    env.close()


def test_parallel_api_test_featurized_and_shaped() -> None:
    parallel_api_test(KitchenParallelEnv(layout="medium", obs="featurized", reward="shaped"))


@pytest.mark.parametrize("obs", ["lossless", "featurized"])
def test_parallel_seeding_is_deterministic(obs: str) -> None:
    parallel_seed_test(lambda: KitchenParallelEnv(layout="cramped_room", obs=obs), 300)


def _rollout(env: KitchenGymEnv, seed: int, n: int) -> list:
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs.tobytes()]
    for _ in range(n):
        obs, reward, _, truncated, info = env.step(env.action_space.sample())
        out.append((obs.tobytes(), reward, info["partner_action"], truncated))
    return out


@pytest.mark.parametrize("partner", ["robot", "sim", "random"])
def test_single_env_seeding_is_deterministic(partner: str) -> None:
    a = KitchenGymEnv(layout="medium", partner=partner)
    b = KitchenGymEnv(layout="medium", partner=partner)
    assert _rollout(a, 5, 150) == _rollout(b, 5, 150)
    assert _rollout(a, 5, 150) == _rollout(a, 5, 150)  # and again after a reset


def test_the_robot_partner_is_the_session_robot() -> None:
    """The env's kitchen follows the Session's: same state after every step, same score."""
    env = KitchenGymEnv(layout="easy")
    env.reset(seed=2)
    session = env.partner.session
    total, truncated = 0.0, False
    rng = np.random.default_rng(0)
    while not truncated:
        _, reward, _, truncated, _ = env.step(int(rng.integers(6)))
        total += reward
        assert session.state == env.game.state
    assert total == session.score > 0  # the robot serves soups even with a random human
    assert env.partner.session is None  # the trial was closed at the end


def test_robot_messages_reach_the_learner() -> None:
    env = KitchenGymEnv(layout="medium", mode="superactive")
    env.reset(seed=0)
    said = []
    for _ in range(60):
        *_, info = env.step(ACTION_INDEX["stay"])
        said += info["robot_messages"]
    assert any(kind == "instruction" for kind, _ in said), said


def test_partial_credit_is_the_kitchens() -> None:
    """A wrong soup served on a partial-credit layout scores the kitchen's partial credit."""
    env = KitchenParallelEnv(layout="easy", render_mode="ansi")
    env.reset(seed=0)
    layout = env.layout
    assert layout.rules.partial_credit
    serving = layout.serving[0].cell
    human = layout.seats.human
    spot = next(c for c in layout.free_cells for d in (UP, LEFT, RIGHT, (0, 1))
                if (c[0] + d[0], c[1] + d[1]) == serving)
    facing = (serving[0] - spot[0], serving[1] - spot[1])
    order = env.game.kitchen.scorer.current_order(0)
    wrong = Soup(order.ingredients[:-1] + ("tomato",), 20, 20)
    chefs = list(env.game.state.chefs)
    other = next(c for c in layout.free_cells if c != spot)
    chefs[human] = Chef(spot, facing, wrong)
    chefs[1 - human] = Chef(other, UP)
    env.game.state = env.game.state._replace(chefs=tuple(chefs))
    actions = {"human": ACTION_INDEX["interact"], "robot": ACTION_INDEX["stay"]}
    _, rewards, _, _, infos = env.step(actions)
    points = env.game.kitchen.scorer.points(wrong.ingredients, 0)
    assert 0 < points < order.value
    assert rewards == {"human": points, "robot": points}
    assert infos["human"]["sparse_reward"] == points


def test_shaped_reward_option_and_factor() -> None:
    sparse = KitchenParallelEnv(layout="cramped_room")
    shaped = KitchenParallelEnv(layout="cramped_room", reward="shaped", shaping_factor=0.5,
                                shaping={"PLACEMENT_IN_POT_REW": 10})
    for env in (sparse, shaped):
        env.reset(seed=0)
    assert sparse.kitchen_state.chefs[sparse.layout.seats.robot].cell == (1, 2)
    got = []
    # The robot walks to the onions, takes one, walks under the pot and puts it in.
    for move in ["up", "left", "interact", "right", "up", "interact"]:
        pair = {"robot": ACTION_INDEX[move], "human": ACTION_INDEX["stay"]}
        got.append((sparse.step(pair)[1]["robot"], shaped.step(pair)[1]["robot"]))
    assert got == [(0.0, 0.0)] * 5 + [(0.0, 5.0)]  # 0 sparse + 0.5 * 10 for the potting
    with pytest.raises(EnvError, match="unknown shaping params"):
        KitchenParallelEnv(layout="easy", shaping={"POT_DISTANCE_REW": 1})


def test_render_ascii_and_rgb() -> None:
    env = KitchenParallelEnv(layout="medium", render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == render_state(env.layout, env.kitchen_state)
    rgb = KitchenParallelEnv(layout="medium", render_mode="rgb_array")
    rgb.reset(seed=0)
    first = rgb.render()
    assert first.dtype == np.uint8 and first.shape == (rgb.layout.height * 24,
                                                       rgb.layout.width * 24, 3)
    rgb.step({"human": ACTION_INDEX["left"], "robot": ACTION_INDEX["right"]})
    assert not np.array_equal(first, rgb.render())
    assert KitchenParallelEnv(layout="medium").render() is None


def test_start_state_layouts_in_the_envs() -> None:
    env = KitchenParallelEnv(layout=TUTORIAL_1)
    obs, _ = env.reset(seed=0)
    pot = LOSSLESS_LAYERS.index("onions_in_pot")
    assert obs["robot"][2, 2, pot] == 2 and obs["human"][2, 2, pot] == 2
    parallel_api_test(env, num_cycles=500)
    single = gymnasium.make(ENV_ID, layout=TUTORIAL_1)
    check_env(single.unwrapped)
    single.reset(seed=1)
    truncated = False
    while not truncated:
        *_, truncated, _ = single.step(single.action_space.sample())


def test_start_state_layouts_in_the_cli() -> None:
    from typer.testing import CliRunner

    from hrtml_core.cli import make_app

    result = CliRunner().invoke(make_app(), ["layouts", "show", TUTORIAL_1])
    assert result.exit_code == 0, result.output
    assert "start state (objects placed)" in result.output
    assert "pot 11 at (2, 2): onion, onion (not cooking)" in result.output


@pytest.mark.parametrize(("kw", "message"), [
    ({"obs": "pixels"}, "unknown observation 'pixels'"),
    ({"reward": "dense"}, "unknown reward 'dense'"),
    ({"render_mode": "human"}, "unknown render mode 'human'"),
    ({"horizon": 0}, "horizon 0 must be more than the start tick 0"),
])
def test_bad_arguments_are_one_line_errors(kw: dict, message: str) -> None:
    with pytest.raises(EnvError, match=message):
        KitchenParallelEnv(layout="easy", **kw)


def test_bad_partners_and_actions() -> None:
    with pytest.raises(EnvError, match="the learner is the human, not the robot"):
        KitchenGymEnv(layout="easy", partner="robot", learner="robot")
    with pytest.raises(EnvError, match="the learner is the robot, not the human"):
        KitchenGymEnv(layout="easy", partner="greedy", learner="human")
    with pytest.raises(Exception, match="unknown human_model 'nobody'"):
        KitchenGymEnv(layout="easy", partner="nobody")
    env = KitchenParallelEnv(layout="easy")
    env.reset()
    with pytest.raises(EnvError, match="invalid action 7"):
        env.step({"human": 7, "robot": 0})
    with pytest.raises(EnvError, match="no action for robot"):
        env.step({"human": 0})
    env.step({"human": "interact", "robot": np.int64(4)})  # names and numpy ints are fine


def test_policy_partner_sees_its_own_observation() -> None:
    seen = []

    def policy(obs):
        seen.append(obs)
        return "interact"

    env = KitchenGymEnv(layout="cramped_room", partner=policy)
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)
    assert info["partner_action"] == ACTION_INDEX["interact"]
    ours, theirs = env.game.encoder.encode(env.game.state)
    assert np.array_equal(seen[0][:, :, 0], KitchenParallelEnv(layout="cramped_room")
                          .reset()[0]["robot"][:, :, 0])
    assert not np.array_equal(ours, theirs)


def test_registered_as_env_plugins(pm) -> None:
    """register_envs fills the `env` registry; the plugin manager imports no env library."""
    assert pm.registry("env").names() == ["parallel", "single"]
    env = pm.registry("env").get("parallel")(layout="hard")
    assert env.possible_agents == ["human", "robot"]
    code = ("import sys; from hrtml_core.plugins import get_plugin_manager; "
            "pm = get_plugin_manager(); pm.registry('env'); "
            "print(sorted(m for m in ('pettingzoo', 'gymnasium', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_gymnasium_make_from_a_fresh_process() -> None:
    code = ("import gymnasium; env = gymnasium.make('hrtml_plugins.envs.single:hrtml/Kitchen-v0',"
            " layout='easy', partner='random'); obs, _ = env.reset(seed=0); print(obs.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "(7, 6, 26)"


def test_the_docs_examples_run(capsys) -> None:
    """docs/envs.md's random-policy examples, as written (the first is ten lines)."""
    import re

    text = (Path(__file__).parents[1] / "docs" / "envs.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.DOTALL)
    assert len(blocks[0].strip().splitlines()) == 10
    for block in blocks[:2]:
        exec(compile(block, "docs/envs.md", "exec"), {})  # noqa: S102 - our own docs
    assert "team score" in capsys.readouterr().out
