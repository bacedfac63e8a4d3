"""What both envs share: the layout, the kitchen, observations, rewards and pictures.

Actions are integers in Overcooked-AI's order (`Action.INDEX_TO_ACTION`: up, down, right,
left, stay, interact), so policies trained on Overcooked-AI pick the same moves here; the
names are accepted too. Rewards: the kitchen's sparse delivery reward (HRT-ML's partial
credit included when the layout turns it on), shared by both chefs; with
`reward="shaped"` each chef also gets `shaping_factor` times its own Overcooked-AI shaped
reward, as human_aware_rl trains (`sparse + factor * shaped_r_by_agent[i]`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
from hrtml_plugins.envs.encoding import FlatEncoder, LosslessEncoder
from hrtml_plugins.envs.picture import Painter
from hrtml_plugins.envs.shaping import Shaper

from hrtml_core.errors import HrtmlError
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.layout_files import load_layout
from hrtml_core.kitchen.render import render_state
from hrtml_core.kitchen.rules import Kitchen
from hrtml_core.kitchen.state import KitchenState, StepResult

ENV_ACTIONS: tuple[str, ...] = ("up", "down", "right", "left", "stay", "interact")
"""Action index -> name, Overcooked-AI's order."""
ACTION_INDEX = {name: i for i, name in enumerate(ENV_ACTIONS)}
OBSERVATIONS = ("lossless", "featurized")
REWARDS = ("sparse", "shaped")
RENDER_MODES = ("ansi", "rgb_array")

Observation = Literal["lossless", "featurized"]


class EnvError(HrtmlError, ValueError):
    """A bad env argument or action (one line, naming what was expected)."""


def action_name(action: Any) -> str:
    """An action index (Overcooked-AI's order) or name as the kitchen's action name."""
    if isinstance(action, str):
        if action in ACTION_INDEX:
            return action
    else:
        try:
            index = int(action)
        except (TypeError, ValueError):
            index = -1
        if 0 <= index < len(ENV_ACTIONS) and index == action:
            return ENV_ACTIONS[index]
    raise EnvError(f"invalid action {action!r}: an index 0-5 ({', '.join(ENV_ACTIONS)}) or "
                   "one of those names")


def choose(value: str | None, allowed: tuple[str, ...], what: str) -> str | None:
    if value is not None and value not in allowed:
        raise EnvError(f"unknown {what} {value!r}; one of {', '.join(allowed)}")
    return value


class Game:
    """One kitchen for an env: reset, step, observe, reward, render."""

    def __init__(self, layout: str | Path | Layout, horizon: int | None, obs: str,
                 reward: str, shaping: Mapping[str, float] | None, shaping_factor: float,
                 render_mode: str | None) -> None:
        self.layout = layout if isinstance(layout, Layout) else load_layout(layout)
        self.kitchen = Kitchen(self.layout)
        self.horizon = self.layout.trial.ticks if horizon is None else int(horizon)
        start_tick = self.layout.start.timestep if self.layout.start else 0
        if self.horizon <= start_tick:
            raise EnvError(f"horizon {horizon!r} must be more than the start tick {start_tick}")
        self.obs_kind = choose(obs, OBSERVATIONS, "observation")
        self.reward_kind = choose(reward, REWARDS, "reward")
        self.render_mode = choose(render_mode, RENDER_MODES, "render mode")
        encoder = LosslessEncoder if obs == "lossless" else FlatEncoder
        self.encoder = encoder(self.layout, self.horizon)
        try:
            self.shaper = Shaper(self.layout, shaping)
        except ValueError as exc:
            raise EnvError(str(exc)) from None
        self.factor = float(shaping_factor)
        self._painter: Painter | None = None
        self.state: KitchenState = self.kitchen.reset()
        self.seats = self.layout.seats

    def space_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.encoder.low, self.encoder.high

    def reset(self) -> KitchenState:
        self.state = self.kitchen.reset()
        return self.state

    @property
    def over(self) -> bool:
        return self.state.timestep >= self.horizon

    def step(self, joint: tuple[str, str]) -> tuple[StepResult, tuple[float, float]]:
        before = self.state
        result = self.kitchen.step(before, joint)
        self.state = result.state
        return result, self.shaper.rewards(before, result.events)

    def observe(self) -> tuple[np.ndarray, np.ndarray]:
        """Chef 0's and chef 1's observations of the current state."""
        return self.encoder.encode(self.state)

    def rewards(self, sparse: int, shaped: tuple[float, float]) -> tuple[float, float]:
        if self.reward_kind == "shaped":
            return sparse + self.factor * shaped[0], sparse + self.factor * shaped[1]
        return float(sparse), float(sparse)

    def info(self, chef: int, sparse: int, shaped: tuple[float, float],
             result: StepResult | None) -> dict[str, Any]:
        info: dict[str, Any] = {"chef": chef, "tick": self.state.timestep,
                                "sparse_reward": sparse, "shaped_reward": shaped[chef],
                                "soups_served": self.state.served}
        if result is not None:
            info["events"] = [(str(e.kind), e.chef, e.position, e.item) for e in result.events]
        return info

    def render(self) -> str | np.ndarray | None:
        if self.render_mode == "ansi":
            return render_state(self.layout, self.state)
        if self.render_mode == "rgb_array":
            if self._painter is None:
                self._painter = Painter(self.layout)
            return self._painter.paint(self.state)
        return None
