"""The rules backend's subtask assignment: HRT-ML's Manager rules, in order.

1. never the same subtask to both chefs; 2. emergencies first; 3. keep the
robot busy rather than wait for the human; 4. higher priority first, then
lower cost; with the type constraints of what each chef holds, and the
human's preferences, weighed against the team's progress (deference.py): a step
the human prefers is left to a free human who is near it, taken by the robot
when the human is far from it or busy with another step.
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.deference import leave_to_human

from hrtml_core.graph.progress import leads_on
from hrtml_core.graph.subtask import Subtask
from hrtml_core.reasoning.checks import takeable
from hrtml_core.reasoning.instructions import instruction
from hrtml_core.reasoning.ranking import rank
from hrtml_core.reasoning.requests import AssignmentAnswer, Situation


def pick(situation: Situation, who: str, exclude: set[int]) -> Subtask | None:
    """The best open subtask for one chef, or None."""
    # The robot sees the steps a free human prefers too: it weighs them (deference.py).
    options = takeable(situation, who, exclude, preferences=who == "human")
    best, best_key = None, None
    for node, cost in options:
        claimed = node.preferred not in (None, who)
        if who == "robot" and node.preferred == "human" and "human" in situation.free:
            if leave_to_human(node, situation, cost):
                continue  # the human prefers it and is free and near enough to do it
            claimed = False  # free but far: waiting for them would hold the soup up
        key = rank(node, who, cost, claimed, leads_on(node, situation.graph))
        if best_key is None or key < best_key:
            best, best_key = node, key
    return best


def assign(situation: Situation) -> AssignmentAnswer:
    free = set(situation.free)
    taken = situation.taken
    robot = human = None
    if "robot" in free:
        robot = pick(situation, "robot", taken)
        if robot is not None:
            taken.add(robot.id)
    if "human" in free:
        human = pick(situation, "human", taken)
    text = ""
    if human is not None:
        cell = situation.state.chefs[situation.human].cell
        text = instruction(human, situation.layout, cell, situation.costs)
    return AssignmentAnswer(
        robot_subtask=robot.id if robot else None,
        human_subtask=human.id if human else None,
        instruction=text,
    )
