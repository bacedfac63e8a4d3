"""The built-in simulated partners: greedy, follower and the parametric sim.

All three are `HumanSource`s built by `factory(layout, chef, seed, params=None)`.
They are simulations for evaluating the robot, not models of real people:
see docs/humans.md for what they leave out.
"""

from __future__ import annotations

import random
from typing import Any

from hrtml_plugins.humans.base import (
    SimulatedHuman,
    best,
    candidates,
    no_params,
)
from hrtml_plugins.humans.phrasings import (
    NO,
    PERSONAS,
    PHRASINGS,
    REQUEST_COOLDOWN_SECONDS,
    WHEN,
    YES,
    Persona,
    Phrasing,
)
from hrtml_plugins.humans.population import sample_population
from pydantic import BaseModel, ConfigDict, Field

from hrtml_core.framework.humans import HumanView, RobotMessage
from hrtml_core.kitchen.layout import Layout

RANDOM_ACTIONS: tuple[str, ...] = ("up", "down", "left", "right", "stay")
"""What an unskilled tick does: a step or a pause, never an interact (that could throw food)."""


class GreedyHuman(SimulatedHuman):
    """Does the most useful open subtask by itself and never talks.

    A competent but silent partner: the baseline for what the robot achieves
    without language. Questions and suggestions go unanswered (the session
    drops them after its wait).
    """

    name = "greedy"

    def __init__(self, layout: Layout, chef: int, seed: int = 0,
                 params: dict[str, Any] | None = None) -> None:
        no_params(self.name, params)
        super().__init__(layout, chef, seed)

    def choose(self, view: HumanView) -> int | None:
        if not self.still_good(view, self.current):
            pick = best(view, candidates(view))
            self.commit(view, pick.id if pick is not None else None)
        return self.current


class FollowerHuman(SimulatedHuman):
    """Does what the robot's shown instruction says, or what it agreed to; else waits.

    The upper bound of compliance: it shows what the robot's own instructions
    and suggestions are worth, and that without them (inactive, passive) it
    contributes nothing. Every suggestion is accepted.
    """

    name = "follower"

    def __init__(self, layout: Layout, chef: int, seed: int = 0,
                 params: dict[str, Any] | None = None) -> None:
        no_params(self.name, params)
        super().__init__(layout, chef, seed)

    def choose(self, view: HumanView) -> int | None:
        # Fairness: the Manager's pick is read only when the mode showed it.
        if view.instruction is not None and view.suggested is not None:
            self.commit(view, view.suggested.id)
        if not self.still_good(view, self.current):
            # What it agreed to (an accepted suggestion marks subtasks "prefers human")
            # is being told too, and so is using what it holds (the onion it was told to
            # get goes in the pot): without these it would say yes and then stand still.
            holding = view.state.chefs[view.chef].held is not None
            agreed = [s for s in candidates(view) if holding or s.preferred == "human"]
            pick = best(view, agreed)
            self.commit(view, pick.id if pick is not None else None)
        return self.current

    def answer(self, message: RobotMessage, view: HumanView) -> str | None:
        if message.kind == "suggestion":
            return "yes"
        if message.kind == "question":
            return self.answer_question(None)
        return None


class SimParams(BaseModel):
    """The sim's settings; each a probability except `reading_ticks`."""

    model_config = ConfigDict(extra="forbid")

    skill: float = Field(default=0.8, ge=0, le=1)
    """Chance of picking the best subtask (else a random takeable one) and, every tick, of
    moving optimally (else a random step or pause)."""
    compliance: float = Field(default=0.7, ge=0, le=1)
    """Chance of following a shown instruction, and of accepting a suggestion."""
    reading_ticks: int = Field(default=2, ge=0, le=40)
    """Ticks spent standing still per robot message heard."""
    initiative: float = Field(default=0.1, ge=0, le=1)
    """Chance per second of game time of saying something unprompted (when chat is allowed)."""


class SimHuman(SimulatedHuman):
    """A parametric partner: imperfect, partly compliant, slowed by chatter, sometimes talkative.

    Deterministic given the seed: separate random streams for choosing,
    moving and talking (all from `random.Random(seed)`) keep one habit from
    shifting the others' draws. `SimHuman.sample_population(n, seed)` draws a
    population of sim participants (`hrtml eval --humans sim` uses it).
    """

    name = "sim"
    sample_population = staticmethod(sample_population)

    def __init__(self, layout: Layout, chef: int, seed: int = 0,
                 params: dict[str, Any] | None = None) -> None:
        super().__init__(layout, chef, seed)
        self.params = SimParams.model_validate(params or {})
        root = random.Random(seed)
        self._pick_rng = random.Random(root.getrandbits(64))
        self._move_rng = random.Random(root.getrandbits(64))
        self._talk_rng = random.Random(root.getrandbits(64))
        self.persona: Persona = self._talk_rng.choice(PERSONAS)
        self.reading = 0
        """Ticks of reading still ahead (the sim stays meanwhile)."""
        self.lost_ticks = 0
        self.random_moves = 0
        self.followed = 0
        self.ignored = 0
        self._instruction_seen: tuple[int, int, int] | None = None
        self._said_at: dict[str, int] = {}
        self._last_plain: str | None = None
        tick_s = layout.trial.tick_seconds
        self._talk_per_tick = 1 - (1 - self.params.initiative) ** tick_s
        self._cooldown = round(REQUEST_COOLDOWN_SECONDS / tick_s)

    # ------------------------------------------------------------ choosing --
    def _consider_instruction(self, view: HumanView) -> None:
        """A shown instruction is followed with chance `compliance` (one draw per instruction)."""
        if view.instruction is None or view.suggested is None or view.graph is None:
            return
        key = (id(view.graph), view.suggested.id, view.tick)
        if key == self._instruction_seen:
            return
        self._instruction_seen = key
        if self._talk_rng.random() < self.params.compliance and view.suggested.id in view.graph:
            self.commit(view, view.suggested.id)
            self.followed += 1
        else:
            self.ignored += 1

    def choose(self, view: HumanView) -> int | None:
        self._consider_instruction(view)
        if self.still_good(view, self.current):
            return self.current
        options = candidates(view)
        if not options:
            pick = None
        elif self._pick_rng.random() < self.params.skill:
            pick = best(view, options)
        else:
            pick = self._pick_rng.choice(options)
        self.commit(view, pick.id if pick is not None else None)
        return self.current

    def act(self, view: HumanView) -> str:
        # An instruction is shown on one tick only: take it in even while still reading.
        self._consider_instruction(view)
        if self.reading > 0:
            self.reading -= 1
            self.lost_ticks += 1
            return "stay"
        subtask = self.choose(view)
        if self._move_rng.random() >= self.params.skill:
            self.random_moves += 1
            return self._move_rng.choice(RANDOM_ACTIONS)
        return self.walk(view, subtask)

    # ------------------------------------------------------------- talking --
    def hear(self, message: RobotMessage) -> None:
        super().hear(message)
        self.reading += self.params.reading_ticks

    def answer(self, message: RobotMessage, view: HumanView) -> str | None:
        if message.kind == "suggestion":
            accept = self._talk_rng.random() < self.params.compliance
            return self._talk_rng.choice(YES if accept else NO)
        if message.kind == "question":
            return self.answer_question(self._last_plain)
        return None

    def _may_say(self, phrasing: Phrasing, view: HumanView) -> bool:
        if phrasing.kind == "preference":
            return phrasing.persona == self.persona and phrasing.text not in self._said_at
        last = self._said_at.get(phrasing.text)
        return (last is None or view.tick - last >= self._cooldown) and \
            WHEN[phrasing.when](view)

    def initiate(self, view: HumanView) -> str | None:
        if self._talk_rng.random() >= self._talk_per_tick:
            return None
        options = [p for p in PHRASINGS if self._may_say(p, view)]
        if not options:
            return None
        phrasing = self._talk_rng.choice(options)
        self._said_at[phrasing.text] = view.tick
        self._last_plain = phrasing.plain
        return phrasing.text
