"""What the Manager asks of the robot (a `Goal`), and which of its targets the robot heads for.

A goal names places; the executor picks one of them every tick
(`TargetChooser`): a target it can use with what it holds, cheap to reach
around the human, and the one it already heads for unless another is clearly
cheaper, so it does not dither between two pots.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator

from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import Chef, KitchenState
from hrtml_core.kitchen.usable import usable_tile
from hrtml_core.planning import CostTable, Plan, Planner

Status = Literal["idle", "moving", "arrived", "interacting", "blocked", "yielding", "unreachable"]

SWITCH_MARGIN = 3
"""Another target must be this many actions cheaper before the robot switches to it."""
BLOCKED_PENALTY = 6
"""Expected wait added to a target reachable only through the human, when comparing targets."""


class Goal(BaseModel):
    """Where the Manager wants the robot: target positions to interact with, or a floor cell.

    A goal has either `targets` (position ids; the robot picks the cheapest
    usable, reachable one) or a `destination` (a free cell). A destination
    goal does not interact unless `interact=True` is given explicitly (then it
    interacts once with whatever it faces on arrival). A target goal with
    `interact=False` stops facing the target ("arrived").
    """

    model_config = ConfigDict(frozen=True)

    targets: tuple[int, ...] = ()
    destination: tuple[int, int] | None = None
    interact: bool = True
    label: str = ""

    @model_validator(mode="before")
    @classmethod
    def _moves_do_not_interact(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("destination") is not None \
                and "interact" not in data:
            data = {**data, "interact": False}
        return data

    @model_validator(mode="after")
    def _one_kind(self) -> Goal:
        if bool(self.targets) == (self.destination is not None):
            raise ValueError("a goal has either targets (position ids) or a destination, not both")
        return self


def check_goal(goal: Goal, layout: Layout) -> None:
    """ValueError when the goal names no position of the layout, or a destination off the floor."""
    for t in goal.targets:
        if not 0 <= t < len(layout.positions):
            raise ValueError(f"goal {goal.label!r}: no position {t} in layout {layout.name!r}")
    if goal.destination is not None and not layout.is_free(goal.destination):
        raise ValueError(f"goal {goal.label!r}: destination {goal.destination} is not "
                         f"a free cell of layout {layout.name!r}")


class TargetChooser:
    """Picks the target of a goal to head for, and the plan there around the human."""

    def __init__(self, layout: Layout, planner: Planner, table: CostTable) -> None:
        self.layout = layout
        self.planner = planner
        self._table = table
        self._stations = tuple((p.tile, p.cell) for p in layout.positions)

    def choose(
        self, state: KitchenState, me: Chef, human: Cell, goal: Goal, current: int | None
    ) -> tuple[int, Plan | None] | None:
        """The target to head for and its plan around the human (None: blocked by the human).

        Candidates are the usable targets, or all targets when none is usable
        (the Manager's call). Targets are compared by plan cost around the
        human, or their free cost plus `BLOCKED_PENALTY` when only the human's
        cell leads there; the `current` target is kept unless another is
        `SWITCH_MARGIN` cheaper. None when no target is reachable at all.
        """
        table = self._table
        held, objects, capacity = me.held, state.objects, self.layout.rules.pot_capacity
        stations = self._stations
        cands = [t for t in goal.targets
                 if usable_tile(stations[t][0], objects.get(stations[t][1]), held, capacity)] \
            or list(goal.targets)
        bounds = []
        for order, t in enumerate(cands):
            c = table.cost(me.cell, me.facing, t)
            if c is not None:
                bounds.append((c, order, t))
        if not bounds:
            return None
        bounds.sort()
        avoid = human if human in table.index and human != me.cell else None
        seen: dict[int, tuple[int, Plan | None]] = {}
        best: tuple[int, int, int] | None = None  # (effective cost, order, target)
        for lb, order, t in bounds:
            if best is not None and lb > best[0]:
                break
            seen[t] = self._effective(me, avoid, t, lb)
            if best is None or (seen[t][0], order) < best[:2]:
                best = (seen[t][0], order, t)
        assert best is not None
        cur = current
        if cur is not None and cur != best[2] and cur in cands:
            if cur not in seen:
                lb = table.cost(me.cell, me.facing, cur)
                if lb is not None and lb < best[0] + SWITCH_MARGIN:
                    seen[cur] = self._effective(me, avoid, cur, lb)
            if cur in seen and seen[cur][0] < best[0] + SWITCH_MARGIN:
                return cur, seen[cur][1]
        return best[2], seen[best[2]][1]

    def _effective(
        self, me: Chef, avoid: Cell | None, target: int, bound: int
    ) -> tuple[int, Plan | None]:
        plan = self.planner.plan(self.layout, me.cell, me.facing, target, avoid)
        if plan is None:
            return bound + BLOCKED_PENALTY, None
        return plan.cost, plan
