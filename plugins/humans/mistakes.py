"""The sim person's mistakes: idling, standing in the other chef's way, a wrong ingredient.

A decision the person makes by themselves is a mistake with the chance their
skill leaves open (person.py); these are what the mistake then is. Each lasts a
bounded time, then the person decides again.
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
"""How long a mistake lasts: standing idle, or lingering in the other chef's way."""
WRONG_INGREDIENT_SECONDS = 13.0
"""How long one tries to get an unasked ingredient into a pot before giving up."""


def start_mistake(person: SimHuman, view: HumanView) -> str:
    """Draw the kind of mistake and set it going; returns the kind."""
    rng = person._pick_rng
    kinds = ["idle", "block"]
    items = [i for i in INGREDIENTS if view.layout.dispensers(i)]
    if items and view.state.chefs[view.chef].held is None:
        kinds.append("wrong_ingredient")
    kind = rng.choice(kinds)
    person.mistakes[kind] += 1
    ticks = math.ceil(MISTAKE_SECONDS / person.tick_s)
    if kind == "block":
        cells = sorted(person.agent.blocking) or sorted(view.layout.free_cells)
        person._errand = ("block", rng.choice(cells), view.tick + ticks + 8)
    elif kind == "wrong_ingredient":
        person._errand = ("wrong_ingredient", rng.choice(items),
                          view.tick + math.ceil(WRONG_INGREDIENT_SECONDS / person.tick_s))
    return kind


def errand_action(person: SimHuman, view: HumanView) -> str | None:
    """One action of the mistake under way, or None when it is over."""
    assert person._errand is not None
    kind, what, until = person._errand
    me = view.state.chefs[view.chef]
    if view.tick >= until:
        person._errand = None
        return None
    if kind == "block":
        goal = Goal(destination=what, label="in the way")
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
    return executor.act(view.state)
