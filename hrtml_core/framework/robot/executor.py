"""The robot's executor: one action per tick toward the Manager's current goal.

The Manager above says *where* (a `Goal`: some target positions, or a floor
cell); `RobotExecutor.act` says *how*, one of the six actions every tick. It
knows nothing of subtask graphs or LLMs. It replans from the real state on
every tick (a plan costs microseconds), so it never follows a stale plan after
the human moved, and it treats the human as a moving obstacle:

- it plans around the human; when the human is on every route, it waits;
- after two such ticks it *yields* when the human is coming toward it
  (judged from the human's facing and recent cells: states are all it sees),
  or when it stands between the human and a tile the human may need: it
  walks to a refuge that leaves the human a way past (see `yielding.Yielder`),
  stays there a moment, and resumes. Yielding before the human is next to
  it is what makes one-wide corridors work: the side pocket to step into is
  often behind the robot, and once the human reaches it there is none left.
  A cool-down stops it from oscillating between yielding and pushing;
- when idle (or done) on a critical cell next to the human, or when the human
  has been stuck against it, it steps aside the same way;
- two chefs stepping into the same cell both stay (Overcooked's rule), and
  two chefs dodging each other can mirror each other forever: after either,
  it waits one or two ticks (seeded random), which breaks the symmetry.

What it cannot fix: a human that never backs off from a dead end the robot
stands in, or that parks on the only way to the robot's target.

Call `act` exactly once per tick with the state of that tick.
"""

from __future__ import annotations

import random

from hrtml_core.framework.robot.floor_search import FloorSearch
from hrtml_core.framework.robot.goal import Goal, Status, TargetChooser, check_goal
from hrtml_core.framework.robot.yielding import HumanWatch, Yielder
from hrtml_core.kitchen.actions import DIRECTION_OF, DIRECTIONS, step_cell
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import Chef, Item, KitchenState
from hrtml_core.kitchen.usable import usable
from hrtml_core.planning import Plan, Planner, cost_table, replay_moves

__all__ = ["Goal", "RobotExecutor", "Status"]

YIELD_AFTER = 2
"""Consecutive blocked ticks before the robot considers yielding."""


class RobotExecutor:
    """Turns the current `Goal` into one legal action per tick for chef `chef`.

    `planner` is any `Planner` plugin; it is called with the human's cell as
    `avoid`. `seed` drives only the random back-off after collisions.
    """

    def __init__(self, layout: Layout, planner: Planner, chef: int, *, seed: int = 0) -> None:
        if chef not in (0, 1):
            raise ValueError(f"chef must be 0 or 1, not {chef!r}")
        self.layout = layout
        self.planner = planner
        self.chef = chef
        table = cost_table(layout)
        self._index = table.index
        self._cells = table.cells
        critical = set(critical_cells(layout))
        is_critical = tuple(c in critical for c in self._cells)
        self._search = FloorSearch(table)
        self._targets = TargetChooser(layout, planner, table)
        self._watch = HumanWatch(table, is_critical)
        self._yielder = Yielder(layout, table, self._search, self._watch, is_critical,
                                self._route_overlap)
        self._rng = random.Random(seed)
        self._goal: Goal | None = None
        self._status: Status = "idle"
        self.chosen_target: int | None = None
        """The position id the robot is heading for (None for idle and destination goals)."""
        self.last_plan: Plan | None = None
        """The plan behind the last action of a target goal (None when blocked), for logs."""
        self._done = False
        self._blocked = 0
        self._wait = 0
        self._collisions = 0
        self._last_move: tuple[int, Cell] | None = None

    # -- public --------------------------------------------------------------

    @property
    def goal(self) -> Goal | None:
        return self._goal

    @property
    def status(self) -> Status:
        """What the last `act` did (after `set_goal`: "idle" or "moving" until the next act)."""
        return self._status

    def set_goal(self, goal: Goal | None) -> None:
        """Replace the goal (None = idle). Setting the same goal again makes the robot retry it."""
        if goal is not None:
            check_goal(goal, self.layout)
        if goal is None or self._goal is None or goal.targets != self._goal.targets:
            self.chosen_target = None
        self._goal = goal
        self._done = False
        self._blocked = 0
        self._status = "idle" if goal is None else "moving"

    def usable(self, target: int, held: Item | None, state: KitchenState) -> bool:
        """See `hrtml_core.kitchen.usable.usable`."""
        return usable(self.layout, target, held, state)

    def act(self, state: KitchenState) -> str:
        """The robot's action for this tick: one of the six actions, always."""
        me = state.chefs[self.chef]
        other = state.chefs[self.layout.seats.other(self.chef)]
        self._watch.observe(me, other)
        moved_from = self._last_move
        self._last_move = None
        if me.cell not in self._index:  # not a reachable game state; do nothing harmful
            self._status = "blocked"
            return "stay"
        self._yielder.cool_down()
        if moved_from is not None and moved_from[0] == state.timestep - 1:
            if moved_from[1] == me.cell:  # our move onto free floor did not happen: a collision
                self._collisions += 1
                self._wait = self._rng.randint(1, min(1 + self._collisions, 3))
            else:
                self._collisions = 0
                if self._watch.dancing():
                    self._wait = self._rng.randint(1, 2)
        if self._wait > 0:
            self._wait -= 1
            action, status = "stay", "blocked"
        else:
            action, status = self._decide(state, me, other)
        self._status = status
        direction = DIRECTION_OF.get(action)
        if direction is not None and step_cell(me.cell, direction) in self._index:
            self._last_move = (state.timestep, me.cell)
        return action

    # -- decisions -----------------------------------------------------------

    def _decide(self, state: KitchenState, me: Chef, other: Chef) -> tuple[str, Status]:
        if self._yielder.active:
            action = self._yield_step(me, other)
            if action is not None:
                return action, "yielding"
        goal = self._goal
        if goal is None:
            return self._rest(state, me, other, "idle")
        if goal.destination is not None:
            return self._to_cell(state, me, other, goal)
        return self._to_target(state, me, other, goal)

    def _to_target(
        self, state: KitchenState, me: Chef, other: Chef, goal: Goal
    ) -> tuple[str, Status]:
        if self._done:
            return self._rest(state, me, other, "interacting")
        choice = self._targets.choose(state, me, other.cell, goal, self.chosen_target)
        if choice is None:
            self.chosen_target = None
            self.last_plan = None
            self._blocked = 0
            return "stay", "unreachable"
        self.chosen_target, plan = choice
        self.last_plan = plan
        if plan is None:
            return self._when_blocked(state, me, other)
        self._blocked = 0
        if plan.cost == 0:
            if goal.interact:
                self._done = True
                return "interact", "interacting"
            return self._rest(state, me, other, "arrived")
        return plan.actions[0], "moving"

    def _to_cell(
        self, state: KitchenState, me: Chef, other: Chef, goal: Goal
    ) -> tuple[str, Status]:
        assert goal.destination is not None
        ri, di = self._index[me.cell], self._index[goal.destination]
        hi = self._index.get(other.cell, -1)
        if ri == di:
            self._blocked = 0
            if goal.interact and not self._done:
                self._done = True
                return "interact", "interacting"
            return self._rest(state, me, other, "interacting" if self._done else "arrived")
        action = self._search.first_step(ri, di, hi)
        if action is not None:
            self._blocked = 0
            return action, "moving"
        if self._search.distances(di, -1)[ri] >= 0:
            return self._when_blocked(state, me, other)
        return "stay", "unreachable"

    def _when_blocked(self, state: KitchenState, me: Chef, other: Chef) -> tuple[str, Status]:
        """The human is on every route: wait, stepping aside first when in the human's way.

        After `YIELD_AFTER` blocked ticks the robot yields when the human is
        coming toward it, and also when it stands between the human and a
        tile the human may need and a refuge would clear that way: waiting
        in a side pocket rather than in the corridor is what avoids the race
        for the pocket once the human starts walking.
        """
        self._blocked += 1
        yielder = self._yielder
        if self._blocked >= YIELD_AFTER and yielder.cooldown == 0 and (
                (self._watch.approaching(me.cell, other) and yielder.start(state, me, other))
                or yielder.start(state, me, other, strict=True)):
            action = self._yield_step(me, other)
            if action is not None:
                return action, "yielding"
        return "stay", "blocked"

    def _rest(
        self, state: KitchenState, me: Chef, other: Chef, status: Status
    ) -> tuple[str, Status]:
        """Stay, unless standing where the human needs to pass: then step aside.

        Idle, that is on a critical cell next to the human or when the human
        was stuck against us; on a cell the Manager sent us to ("arrived",
        "interacting"), only in the second case.
        """
        if self._yielder.cooldown == 0 and self._watch.in_the_way(me, other, status == "idle") \
                and self._yielder.start(state, me, other):
            action = self._yield_step(me, other)
            if action is not None:
                return action, "yielding"
        return "stay", status

    def _yield_step(self, me: Chef, other: Chef) -> str | None:
        """The next move of the current yield; None when it has ended (blocked count reset)."""
        action = self._yielder.step(me, other)
        if action is None:
            self._blocked = 0
        return action

    def _route_overlap(self, c: int, mask: int) -> int:
        """How many cells of `mask` the robot's route from cell c to its goal crosses."""
        goal = self._goal
        if goal is None or self._done:
            return 0
        if goal.destination is not None:
            walk = self._search.walk(c, self._index[goal.destination])
            if walk is None:
                return 0
            route = walk
        else:
            if self.chosen_target is None:
                return 0
            plan = self.planner.plan(self.layout, self._cells[c], DIRECTIONS[0],
                                     self.chosen_target, None)
            if plan is None:
                return 0
            states = replay_moves(self.layout, self._cells[c], DIRECTIONS[0], plan.actions)
            route = [self._index[cell] for cell, _ in states]
        return sum(1 for i in set(route) if mask >> i & 1)
