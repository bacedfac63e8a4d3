"""The kitchen as a PettingZoo `ParallelEnv`: agents "human" and "robot", both learners.

    env = KitchenParallelEnv(layout="easy")
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

A trial ends by time: at `horizon` ticks every agent is truncated (never terminated) and
`env.agents` empties. The kitchen itself is deterministic; `seed` seeds the spaces.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import gymnasium
from hrtml_plugins.envs.game import ENV_ACTIONS, EnvError, Game, action_name
from pettingzoo import ParallelEnv

from hrtml_core.kitchen.layout import Layout


class KitchenParallelEnv(ParallelEnv):
    """Both chefs as PettingZoo agents; see docs/envs.md for observations and rewards."""

    metadata: ClassVar[dict[str, Any]] = {"name": "hrtml_kitchen_v0", "render_modes": ["ansi", "rgb_array"],
                "render_fps": 4, "is_parallelizable": True}

    def __init__(self, layout: str | Path | Layout = "easy", horizon: int | None = None, *,
                 obs: str = "lossless", reward: str = "sparse",
                 shaping: Mapping[str, float] | None = None, shaping_factor: float = 1.0,
                 render_mode: str | None = None) -> None:
        self.game = Game(layout, horizon, obs, reward, shaping, shaping_factor, render_mode)
        self.layout = self.game.layout
        self.render_mode = render_mode
        self.possible_agents = ["human", "robot"]
        self.agents: list[str] = []
        self._chef = {agent: self.layout.seats.index(agent) for agent in self.possible_agents}
        low, high = self.game.space_bounds()
        self._obs_space = {a: gymnasium.spaces.Box(low, high, dtype=low.dtype)
                           for a in self.possible_agents}
        self._act_space = {a: gymnasium.spaces.Discrete(len(ENV_ACTIONS))
                           for a in self.possible_agents}

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._obs_space[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self._act_space[agent]

    @property
    def kitchen_state(self):
        """The kitchen's current `KitchenState` (for tools; agents get observations)."""
        return self.game.state

    def _observations(self) -> dict[str, Any]:
        obs = self.game.observe()
        return {a: obs[self._chef[a]] for a in self.agents}

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        if seed is not None:
            for i, agent in enumerate(self.possible_agents):
                self._obs_space[agent].seed(seed + i)
                self._act_space[agent].seed(seed + i)
        self.game.reset()
        self.agents = list(self.possible_agents)
        infos = {a: self.game.info(self._chef[a], 0, (0.0, 0.0), None) for a in self.agents}
        return self._observations(), infos

    def step(self, actions: Mapping[str, Any]):
        if not self.agents:
            raise EnvError("the trial is over: call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise EnvError(f"no action for {', '.join(missing)}: step takes one action per "
                           f"agent in env.agents ({', '.join(self.agents)})")
        joint = self.layout.seats.joint({a: action_name(actions[a]) for a in self.agents})
        result, shaped = self.game.step(joint)
        rewards_by_chef = self.game.rewards(result.reward, shaped)
        over = self.game.over
        agents = self.agents
        observations = self._observations()
        rewards = {a: rewards_by_chef[self._chef[a]] for a in agents}
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, over)
        infos = {a: self.game.info(self._chef[a], result.reward, shaped, result) for a in agents}
        if over:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self):
        return self.game.render()

    def close(self) -> None:
        pass
