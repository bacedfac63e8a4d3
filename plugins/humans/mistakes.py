"""The sim person's mistakes: wandering off, standing in the other chef's way, a wrong ingredient.

A decision the person makes by themselves is a mistake with the chance their
skill leaves open (person.py); these are what the mistake then is. Each lasts a
bounded time, then the person decides again.

A mistake is movement, not standing still: in the authors' game logs people moved
on most steps and moved *more* on the hard layout (still 59 % easy, 46 % medium, 36 %
hard), yet scored less there, so a person out of their depth is busy going the wrong
way rather than frozen. *Wandering* is walking to a station the step does not need
(to look: "where do the dishes go?"); *blocking* is lingering in a corridor cell the
other chef needs, until the person sees the robot waiting on them for
`YIELD_SECONDS` and steps aside (people do: the logs' robot was not stuck for long).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from hrtml_plugins.humans.knowledge import INGREDIENTS

from hrtml_core.framework.humans import HumanView
from hrtml_core.framework.robot import Goal
from hrtml_core.kitchen.usable import usable

if TYPE_CHECKING:
    from hrtml_plugins.humans.person import SimHuman

MISTAKE_SECONDS = 3.0
"""How long a mistake lasts: wandering off (also a lost person looking around), or lingering
in the other chef's way."""
WRONG_INGREDIENT_SECONDS = 13.0
"""How long one tries to get an unasked ingredient into a pot before giving up."""
YIELD_SECONDS = 0.75
"""How long the robot waits next to a person in its way before they notice and step aside."""


def start_mistake(person: SimHuman, view: HumanView) -> str:
    """Draw the kind of mistake and set it going; returns the kind."""
    rng = person._pick_rng
    kinds = ["wander", "block"]
    items = [i for i in INGREDIENTS if view.layout.dispensers(i)]
    if items and view.state.chefs[view.chef].held is None:
        kinds.append("wrong_ingredient")
    kind = rng.choice(kinds)
    person.mistakes[kind] += 1
    ticks = math.ceil(MISTAKE_SECONDS / person.tick_s)
    if kind == "block":
        cells = sorted(person.agent.blocking) or sorted(view.layout.free_cells)
        person._errand = ("block", rng.choice(cells), view.tick + ticks + 8)
    elif kind == "wander":
        start_wander(person, view)
    elif kind == "wrong_ingredient":
        person._errand = ("wrong_ingredient", rng.choice(items),
                          view.tick + math.ceil(WRONG_INGREDIENT_SECONDS / person.tick_s))
    return kind


def start_wander(person: SimHuman, view: HumanView) -> None:
    """Walk to a station picked at random, to look (for `MISTAKE_SECONDS`)."""
    stations = [p.id for p in view.layout.positions if not p.is_counter]
    person._errand = ("wander", person._pick_rng.choice(stations),
                      view.tick + math.ceil(MISTAKE_SECONDS / person.tick_s))


def errand_action(person: SimHuman, view: HumanView) -> str | None:
    """One action of the mistake under way, or None when it is over."""
    assert person._errand is not None
    kind, what, until = person._errand
    me = view.state.chefs[view.chef]
    if view.tick >= until or (kind != "wrong_ingredient" and robot_waits_on(person, view)):
        person._errand = None
        return None
    if kind == "block":
        goal = Goal(destination=what, label="in the way")
    elif kind == "wander":
        goal = Goal(targets=(what,), label="looking around")
    elif me.held is None:
        goal = Goal(targets=tuple(p.id for p in view.layout.dispensers(what)),
                    label=f"get {what}")
    elif getattr(me.held, "name", None) == what:
        pots = tuple(p.id for p in view.layout.pots
                     if usable(view.layout, p.id, me.held, view.state))
        if not pots:
            person._errand = None
            return None
        goal = Goal(targets=pots, label=f"{what} in the pot")
    else:
        person._errand = None
        return None
    executor = person.agent.executor
    if executor.goal != goal:
        executor.set_goal(goal)
    action = executor.act(view.state)
    return "stay" if action == "interact" and kind == "wander" else action


def robot_waits_on(person: SimHuman, view: HumanView) -> bool:
    """The robot has stood next to the person for `YIELD_SECONDS`: they see it and yield."""
    me = view.state.chefs[view.chef].cell
    robot = view.state.chefs[view.layout.seats.other(view.chef)].cell
    near = abs(me[0] - robot[0]) + abs(me[1] - robot[1]) == 1
    waited = person.robot_still_ticks * person.tick_s >= YIELD_SECONDS
    return near and waited
