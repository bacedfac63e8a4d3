"""The rules backend's subtask assignment: HRT-ML's Manager rules, in order.

1. never the same subtask to both chefs; 2. emergencies first; 3. keep the
robot busy rather than wait for the human; 4. higher priority first, then
lower cost; with the type constraints of what each chef holds, and the
human's preferences (a subtask the human prefers is left for the human).
"""

from __future__ import annotations

from hrtml_core.graph.subtask import Status, Subtask
from hrtml_core.reasoning.checks import takeable
from hrtml_core.reasoning.instructions import instruction
from hrtml_core.reasoning.requests import AssignmentAnswer, Situation

_FAR = 10_000


def _rank(s: Subtask, who: str, cost: int | None) -> tuple:
    emergency_for_me = s.status == Status.EMERGENCY and (s.preferred in (None, who)
                                                         or s.assignee == who)
    return (
        not emergency_for_me,
        s.soup,                           # the soup on the stove before the next one
        s.preferred not in (None, who),  # someone else prefers it: only if nothing else
        s.preferred != who,               # I prefer it (or the human said I should)
        -s.priority,
        _FAR if cost is None else cost,
        s.id,
    )


def pick(situation: Situation, who: str, exclude: set[int]) -> Subtask | None:
    """The best open subtask for one chef, or None."""
    options = takeable(situation, who, exclude)
    if not options:
        return None
    return min(options, key=lambda option: _rank(option[0], who, option[1]))[0]


def assign(situation: Situation) -> AssignmentAnswer:
    free = set(situation.free)
    taken = {sid for sid in situation.assigned.values() if sid is not None}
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
