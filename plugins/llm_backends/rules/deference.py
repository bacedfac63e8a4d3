"""When the robot leaves a step to the human who prefers it, and when it takes the step itself.

HRT-ML's Manager prompt asks for two things at once: consider "human-reported
preferences for each subtask", and "prioritize assigning subtasks to the robot: if
the robot is free, do not wait for the human to finish". So a preference (the human
said it, or accepted the robot's suggestion of it) is a wish the robot honours, not
a lock that stalls the soup while the robot stands by. The rules backend weighs it
against the team's progress, one step at a time:

- the human is **free and near** the step (they reach it within `WAIT_FACTOR` times
  the robot's cost plus `SLACK_TICKS`): the robot leaves it to them, whatever else
  it has to do. This is what the person asked, and it costs the team little;
- the human is **free but far** from it: the robot takes it as it would any step,
  since waiting for them would hold up the soup for longer than the preference is
  worth;
- the robot **holds what the step uses** (the onion for a put, its dish for plating):
  it does the step itself, since leaving it means putting the item down, being given
  the put-aside item's fetch, and taking it up again;
- the human is **busy** with another step: the robot may take it, after every other
  step of the same soup (`assign._rank`), so the current soup is not left waiting
  for the human to come back.

A person who wants the step sooner is not overruled for long: as soon as they are
nearer than the robot's cost allows, the step is theirs again. The costs are the
planner's actions from each chef's cell, the same table the Manager uses.
"""

from __future__ import annotations

from hrtml_core.graph.subtask import Subtask, TaskType
from hrtml_core.reasoning.instructions import cost_from
from hrtml_core.reasoning.requests import Situation

WAIT_FACTOR = 2.0
"""A free human this many times as far as the robot (plus the slack) is too far to wait for."""
SLACK_TICKS = 4
"""Actions of distance the robot gives away to a free human before it takes the step."""


def leave_to_human(s: Subtask, situation: Situation, robot_cost: int) -> bool:
    """Whether the robot leaves `s`, a step the human prefers, to the human.

    Only for a human who is free (not on another step): a busy human's steps are the
    robot's to take last (see the module). An unreachable step is the human's only
    if they can reach it.
    """
    if s.preferred != "human" or "human" not in situation.free:
        return False
    robot = situation.state.chefs[situation.robot]
    if robot.held is not None and s.task_type != TaskType.MOVING:
        # The step uses what the robot holds (a put, or plating with its dish): leaving
        # it, the robot would put the item down, the put-aside item's fetch would come
        # back to it, and it would take it up again, every other tick, for ever.
        return False
    human = situation.state.chefs[situation.human]
    human_cost = cost_from(s, human.cell, situation.costs)
    if human_cost is None:
        return False  # they cannot get there: the preference cannot be met by them
    return human_cost <= WAIT_FACTOR * robot_cost + SLACK_TICKS
