"""The kitchen as a Gymnasium env: the learner is one chef, a built-in partner the other.

    env = KitchenGymEnv(layout="easy")                    # learner: human, partner: the robot
    env = KitchenGymEnv(layout="easy", partner="greedy")  # learner: robot, partner: greedy human
    env = gymnasium.make("hrtml/Kitchen-v0", layout="easy")   # after importing this module

Importing this module registers `hrtml/Kitchen-v0` with Gymnasium, so
`gymnasium.make("hrtml_plugins.envs.single:hrtml/Kitchen-v0", layout="easy")` works from a
fresh process. Partners are in partners.py; observations, actions and rewards in game.py.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar

import gymnasium
import numpy as np
from hrtml_plugins.envs.game import ENV_ACTIONS, EnvError, Game, action_name, choose
from hrtml_plugins.envs.partners import FIXED_POLICIES, PolicyPartner, SessionPartner

from hrtml_core.kitchen.layout import Layout
from hrtml_core.plugins import HrtmlPluginManager, get_plugin_manager

ENV_ID = "hrtml/Kitchen-v0"


class KitchenGymEnv(gymnasium.Env):
    """One learner chef against a partner; see docs/envs.md."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(self, layout: str | Path | Layout = "easy", horizon: int | None = None, *,
                 partner: str | Callable[[Any], Any] = "robot", learner: str | None = None,
                 mode: str = "passive", backend: str = "rules", planner: str = "greedy-dfs",
                 partner_params: dict[str, Any] | None = None, obs: str = "lossless",
                 reward: str = "sparse", shaping: Mapping[str, float] | None = None,
                 shaping_factor: float = 1.0, render_mode: str | None = None,
                 pm: HrtmlPluginManager | None = None) -> None:
        self.game = Game(layout, horizon, obs, reward, shaping, shaping_factor, render_mode)
        self.layout = self.game.layout
        self.render_mode = render_mode
        session_partner = not callable(partner) and partner not in FIXED_POLICIES
        self.learner = choose(learner, ("human", "robot"), "learner")
        if session_partner:
            seat = "human" if partner == "robot" else "robot"  # the seat left to the learner
            if self.learner not in (None, seat):
                raise EnvError(f"partner {partner!r} plays the other seat: the learner is the "
                               f"{seat}, not the {self.learner}")
            self.learner = seat
        self.learner = self.learner or "human"
        self.chef = self.layout.seats.index(self.learner)
        if session_partner:
            self.partner: SessionPartner | PolicyPartner = SessionPartner(
                str(partner), self.learner, mode=mode, backend=backend, planner=planner,
                params=partner_params, pm=pm or get_plugin_manager())
        else:
            self.partner = PolicyPartner(partner, self.chef)
        low, high = self.game.space_bounds()
        self.observation_space = gymnasium.spaces.Box(low, high, dtype=low.dtype)
        self.action_space = gymnasium.spaces.Discrete(len(ENV_ACTIONS))
        self._started = False

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.game.reset()
        self.partner.reset(self.game, int(self.np_random.integers(2**31 - 1)))
        self._started = True
        return self.game.observe()[self.chef], self.game.info(self.chef, 0, (0.0, 0.0), None)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._started or self.game.over:
            raise EnvError("the trial is over or not started: call reset()")
        result, shaped, extra = self.partner.step(self.game, action_name(action))
        reward = self.game.rewards(result.reward, shaped)[self.chef]
        info = {**self.game.info(self.chef, result.reward, shaped, result), **extra}
        return self.game.observe()[self.chef], reward, False, self.game.over, info

    def render(self):
        return self.game.render()

    def close(self) -> None:
        self.partner.close()


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point=KitchenGymEnv)
