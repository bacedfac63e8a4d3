"""Two reference partners: greedy (competent, silent) and follower (does what it is told).

Both are `HumanSource`s built by `factory(layout, chef, seed, params=None)`; the
parametric `sim` person is in person.py. They are simulations for evaluating the
robot, not models of real people: see docs/humans.md for what they leave out.
"""

from __future__ import annotations

from typing import Any

from hrtml_plugins.humans.base import SimulatedHuman, best, candidates, no_params
from hrtml_plugins.humans.reading import find_step, read_instruction

from hrtml_core.framework.humans import HumanView, RobotMessage
from hrtml_core.kitchen.layout import Layout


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
    """Does what the instruction on screen says, or what it agreed to; else waits.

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
        # The instruction on screen, read as a sentence and found on the plan.
        intent = read_instruction(view.instruction) if view.instruction else None
        step = find_step(intent, view.graph, view.layout) if intent is not None else None
        if step is not None and step.id != self.current:
            self.commit(view, step.id)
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
