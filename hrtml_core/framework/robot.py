"""The robot's motion layer: one action per tick toward the Manager's current goal.

The Manager above says *where* (a `Goal`: some target positions, or a floor
cell); `RobotExecutor.act` says *how*, one of the six actions every tick. It
knows nothing of subtask graphs or LLMs. It replans from the real state on
every tick (a plan costs microseconds), so it never follows a stale plan after
the human moved, and it treats the human as a moving obstacle:

- it plans around the human; when the human is on every route, it waits;
- after two such ticks it *yields* when the human is coming toward it
  (judged from the human's facing and recent cells: states are all it sees),
  or when it stands between the human and a tile the human may need: it
  walks to a refuge that leaves the human a way past (see `_choose_refuge`),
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
from collections import deque
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator

from hrtml_core.kitchen.actions import ACTION_OF, DIRECTION_OF, DIRECTIONS, step_cell
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import Chef, Item, KitchenState
from hrtml_core.kitchen.usable import usable, usable_tile
from hrtml_core.planning import Plan, Planner, cost_table, replay_moves
from hrtml_core.planning.separation import Separation

__all__ = ["Goal", "RobotExecutor", "Status"]

Status = Literal["idle", "moving", "arrived", "interacting", "blocked", "yielding", "unreachable"]

YIELD_AFTER = 2
"""Consecutive blocked ticks before the robot considers yielding."""
SWITCH_MARGIN = 3
"""Another target must be this many actions cheaper before the robot switches to it."""
BLOCKED_PENALTY = 6
"""Expected wait added to a target reachable only through the human, when comparing targets."""
MIN_DWELL = 1
"""Ticks the robot stays on its refuge before resuming."""
COOLDOWN = 4
"""Ticks after a yield during which no new yield starts (no oscillation)."""
MAX_YIELD = 30
"""A yield that has not ended after this many ticks is given up."""
PRESS_MEMORY = 8
"""Ticks the robot remembers that the human was stuck against it (to leave a nook later)."""
_HISTORY = 4
BFS_CACHE = 256
"""Cell searches kept (oldest dropped): bounded memory on any kitchen size."""
REFUGE_CANDIDATES = 64
"""Equally good refuges whose route to the goal is checked (nearest first), at most."""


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
        self._table = table
        self._index = table.index
        self._cells = table.cells
        self._nbr = table.neighbours
        critical = set(critical_cells(layout))
        self._critical = tuple(c in critical for c in self._cells)
        self._stations = tuple((p.tile.value, p.cell) for p in layout.positions)
        index = self._index
        self._front_mask = tuple(  # per position: the cells a chef interacts with it from
            sum(1 << index[c] for dx, dy in DIRECTIONS if (c := (p.x - dx, p.y - dy)) in index)
            for p in layout.positions
        )
        self._bfs_cache: dict[tuple[int, int], tuple[int, ...]] = {}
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
        self._cooldown = 0
        self._refuge: int | None = None
        self._dwell = 0
        self._yield_ticks = 0
        self._history: deque[Cell] = deque(maxlen=_HISTORY)
        self._mine: deque[Cell] = deque(maxlen=3)
        self._likely = 0
        self._pressed = 0
        self._yield_from: Cell | None = None
        self._standing: Cell | None = None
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
            for t in goal.targets:
                if not 0 <= t < len(self.layout.positions):
                    raise ValueError(f"goal {goal.label!r}: no position {t} in layout "
                                     f"{self.layout.name!r}")
            if goal.destination is not None and not self.layout.is_free(goal.destination):
                raise ValueError(f"goal {goal.label!r}: destination {goal.destination} is not "
                                 f"a free cell of layout {self.layout.name!r}")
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
        self._history.append(other.cell)
        self._mine.append(me.cell)
        if other.cell != self._standing:
            self._standing = None
        if self._stuck_against(me.cell, other):
            self._pressed = PRESS_MEMORY
        elif self._pressed:
            self._pressed -= 1
        moved_from = self._last_move
        self._last_move = None
        if me.cell not in self._index:  # not a reachable game state; do nothing harmful
            self._status = "blocked"
            return "stay"
        if self._cooldown:
            self._cooldown -= 1
        if moved_from is not None and moved_from[0] == state.timestep - 1:
            if moved_from[1] == me.cell:  # our move onto free floor did not happen: a collision
                self._collisions += 1
                self._wait = self._rng.randint(1, min(1 + self._collisions, 3))
            else:
                self._collisions = 0
                if self._dancing():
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
        if self._refuge is not None:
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
        choice = self._choose_target(state, me, other.cell, goal)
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
        action = self._step_toward(ri, di, hi)
        if action is not None:
            self._blocked = 0
            return action, "moving"
        if self._bfs(di, -1)[ri] >= 0:
            return self._when_blocked(state, me, other)
        return "stay", "unreachable"

    def _choose_target(
        self, state: KitchenState, me: Chef, human: Cell, goal: Goal
    ) -> tuple[int, Plan | None] | None:
        """The target to head for and its plan around the human (None: blocked by the human).

        Candidates are the usable targets, or all targets when none is usable
        (the Manager's call). Targets are compared by plan cost around the
        human, or their free cost plus `BLOCKED_PENALTY` when only the human's
        cell leads there; the current target is kept unless another is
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
        avoid = human if human in self._index and human != me.cell else None
        seen: dict[int, tuple[int, Plan | None]] = {}
        best: tuple[int, int, int] | None = None  # (effective cost, order, target)
        for lb, order, t in bounds:
            if best is not None and lb > best[0]:
                break
            seen[t] = self._effective(me, avoid, t, lb)
            if best is None or (seen[t][0], order) < best[:2]:
                best = (seen[t][0], order, t)
        assert best is not None
        cur = self.chosen_target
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

    def _when_blocked(self, state: KitchenState, me: Chef, other: Chef) -> tuple[str, Status]:
        """The human is on every route: wait, stepping aside first when in the human's way.

        After `YIELD_AFTER` blocked ticks the robot yields when the human is
        coming toward it, and also when it stands between the human and a
        tile the human may need and a refuge would clear that way: waiting
        in a side pocket rather than in the corridor is what avoids the race
        for the pocket once the human starts walking.
        """
        self._blocked += 1
        if self._blocked >= YIELD_AFTER and self._cooldown == 0 and (
                (self._approaching(me.cell, other) and self._start_yield(state, me, other))
                or self._start_yield(state, me, other, strict=True)):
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
        if self._cooldown == 0 and self._in_the_way(me, other, status == "idle") \
                and self._start_yield(state, me, other):
            action = self._yield_step(me, other)
            if action is not None:
                return action, "yielding"
        return "stay", status

    # -- reading the human ---------------------------------------------------

    def _dancing(self) -> bool:
        """Both chefs stepped back to where they were two ticks ago: mirrored dodging."""
        mine, theirs = self._mine, self._history
        return (len(mine) == 3 and len(theirs) >= 3 and mine[0] == mine[2] != mine[1]
                and theirs[-3] == theirs[-1] != theirs[-2])

    def _stuck_against(self, r: Cell, other: Chef) -> bool:
        """The human has faced us from next to us for two ticks without moving.

        States cannot tell a human pushing against us from one standing there
        facing us; a human that did not move while we made room for it is
        taken to be standing (`_standing`) until it moves.
        """
        h, hist, mine = other.cell, self._history, self._mine
        return (h != self._standing and abs(r[0] - h[0]) + abs(r[1] - h[1]) == 1
                and step_cell(h, other.facing) == r and len(hist) >= 3 and len(mine) >= 3
                and hist[-3] == hist[-2] == h and mine[-3] == mine[-2] == r)

    def _in_the_way(self, me: Chef, other: Chef, idle: bool) -> bool:
        """The human was recently stuck against us, or (idle) we are next to it on a critical cell.

        The memory matters in a one-cell nook: the robot can only leave once
        the human has backed off, and by then the human is no longer next to it.
        """
        r, h = me.cell, other.cell
        if self._pressed:
            return True
        return idle and abs(r[0] - h[0]) + abs(r[1] - h[1]) == 1 \
            and self._critical[self._index[r]]

    def _approaching(self, r: Cell, other: Chef) -> bool:
        """The human is next to us facing us, or walked 2 cells closer over the last 2 ticks.

        A steady approach, not one step: a human wandering about in front of
        the robot must not send it retreating down a corridor. Far away, the
        human's facing is no evidence (it turns at every corner), so it is
        used only next to us.
        """
        h = other.cell
        if h not in self._index:
            return False
        dist = self._table.distance
        d = dist(h, r)
        if d is None:
            return False
        if d == 1:
            return h != self._standing and step_cell(h, other.facing) == r
        hist = self._history
        if len(hist) < 3 or hist[-3] not in self._index:
            return False
        before = dist(hist[-3], r)
        return before is not None and before - d >= 2

    # -- yielding ------------------------------------------------------------

    def _start_yield(
        self, state: KitchenState, me: Chef, other: Chef, strict: bool = False
    ) -> bool:
        hi = self._index.get(other.cell, -1)
        if hi < 0:
            return False
        self._likely = self._likely_cells(other, state)
        refuge = self._choose_refuge(self._index[me.cell], hi, strict)
        if refuge is None:
            return False
        self._refuge, self._dwell, self._yield_ticks = refuge, 0, 0
        self._yield_from = other.cell
        self._pressed = 0
        return True

    def _likely_cells(self, other: Chef, state: KitchenState) -> int:
        """Bitmask of the cells the human may be heading for: in front of tiles it can use now.

        What the human holds says where it is going (an onion: a pot that
        takes it; empty hands: a dispenser, an item on a counter, a pot to
        start). Putting something down on a counter is left out: any counter
        will do for that, so it says nothing about where the human goes.
        """
        mask, held, objects = 0, other.held, state.objects
        capacity = self.layout.rules.pot_capacity
        for i, (tile, cell) in enumerate(self._stations):
            if (tile != "X" or held is None) and \
                    usable_tile(tile, objects.get(cell), held, capacity):
                mask |= self._front_mask[i]
        return mask

    def _end_yield(self, other: Chef) -> None:
        if other.cell == self._yield_from:  # it did not use the room we made: it is standing
            self._standing = other.cell
        self._refuge = None
        self._cooldown = COOLDOWN
        self._blocked = 0

    def _yield_step(self, me: Chef, other: Chef) -> str | None:
        """The next move of the current yield; None when it has ended."""
        assert self._refuge is not None
        self._yield_ticks += 1
        ri = self._index[me.cell]
        hi = self._index.get(other.cell, -1)
        if ri == self._refuge:
            self._dwell += 1
            if self._dwell > MIN_DWELL or self._yield_ticks > MAX_YIELD:
                self._end_yield(other)
                return None
            return "stay"
        if self._yield_ticks > MAX_YIELD:
            self._end_yield(other)
            return None
        action = self._step_toward(ri, self._refuge, hi)
        if action is None and hi >= 0:  # the human cut us off from the refuge: pick another
            refuge = self._choose_refuge(ri, hi)
            if refuge is not None:
                self._refuge = refuge
                action = self._step_toward(ri, refuge, hi)
        if action is None:
            self._end_yield(other)
        return action

    def _choose_refuge(self, ri: int, hi: int, strict: bool = False) -> int | None:
        """A cell to step aside to, or None when no cell is better than staying.

        The human is presumed to be heading past us, into B: our cell and the
        cells it can reach only through our cell. Candidates are the cells we
        can reach without crossing the human, ranked by the cells of B the
        human could no longer reach with us standing there: first those it
        likely heads for (`_likely_cells`), then all; then by how many cells of
        B our own route to the goal crosses from there (so we step into a
        pocket between us and our goal, not ahead of the human); then critical
        cells last, fewer steps, row-major order.
        """
        sep = Separation(self._nbr, hi)  # what each cell cuts off from the human, in one search
        behind = sep.lost_mask(ri)
        likely = behind & self._likely
        lost_behind, lost_likely = sep.counter(behind), sep.counter(likely)
        dist = self._bfs(ri, hi)
        scored: list[tuple[tuple[int, int], int, int]] = []
        for c, d in enumerate(dist):
            if d > 0:
                scored.append(((lost_likely.count(c), lost_behind.count(c)), d, c))
        if not scored:
            return None
        least = min(s[0] for s in scored)
        if least >= (likely.bit_count(), behind.bit_count()) \
                or (strict and least[0] >= likely.bit_count()):
            return None
        cells, critical = self._cells, self._critical
        # Ranked by (route overlap, critical, steps, row, column): the route check plans,
        # so it runs nearest first and stops at an overlap of 0 or REFUGE_CANDIDATES.
        tied = sorted((critical[c], d, cells[c][1], cells[c][0], c)
                      for s, d, c in scored if s == least)
        best: tuple[int, bool, int, int, int, int] | None = None
        for rest in tied[:REFUGE_CANDIDATES]:
            key = (self._route_overlap(rest[-1], behind), *rest)
            if best is None or key < best:
                best = key
            if key[0] == 0:
                break
        assert best is not None
        return best[-1]

    def _route_overlap(self, c: int, mask: int) -> int:
        """How many cells of `mask` the robot's route from cell c to its goal crosses."""
        goal = self._goal
        if goal is None or self._done:
            return 0
        if goal.destination is not None:
            dist = self._bfs(self._index[goal.destination], -1)
            if dist[c] < 0:
                return 0
            route, cur = [c], c
            while dist[cur] > 0:
                cur = next(n for n in self._nbr[cur] if n >= 0 and dist[n] == dist[cur] - 1)
                route.append(cur)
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

    # -- grid search (cell indices of the cost table) -------------------------

    def _bfs(self, src: int, avoid: int) -> tuple[int, ...]:
        """Steps from `src` to every cell without entering `avoid` (-1 unreachable); cached."""
        key = (src, avoid)
        got = self._bfs_cache.get(key)
        if got is not None:
            return got
        nbr = self._nbr
        dist = [-1] * len(self._cells)
        if src != avoid:
            dist[src] = 0
            frontier = [src]
            while frontier:
                nxt = []
                for c in frontier:
                    for n in nbr[c]:
                        if n >= 0 and n != avoid and dist[n] < 0:
                            dist[n] = dist[c] + 1
                            nxt.append(n)
                frontier = nxt
        got = tuple(dist)
        if len(self._bfs_cache) >= BFS_CACHE:
            self._bfs_cache.pop(next(iter(self._bfs_cache)))
        self._bfs_cache[key] = got
        return got

    def _step_toward(self, ri: int, di: int, hi: int) -> str | None:
        """The first move of a shortest walk from cell ri to cell di around cell hi."""
        dist = self._bfs(di, hi)
        if dist[ri] <= 0:
            return None
        for a, n in enumerate(self._nbr[ri]):
            if n >= 0 and n != hi and dist[n] == dist[ri] - 1:
                return ACTION_OF[DIRECTIONS[a]]
        return None
