"""The robot's motion layer: reaching targets, choosing among them, yielding, never raising."""

from __future__ import annotations

import random
from collections.abc import Callable

import pytest
from hrtml_plugins.planners import AStarPlanner, GreedyDFSPlanner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from hrtml_core.framework.robot import Goal, RobotExecutor
from hrtml_core.kitchen import (
    ACTIONS,
    DIRECTION_OF,
    DIRECTIONS,
    Chef,
    EventKind,
    Kitchen,
    KitchenState,
    Layout,
    Soup,
    builtin_layout_names,
    load_layout,
)
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.usable import usable
from hrtml_core.planning import cost_table

ASTAR = AStarPlanner()
UP = (0, -1)
STATUSES = {"idle", "moving", "arrived", "interacting", "blocked", "yielding", "unreachable"}
READY = Soup(("onion", "onion", "onion"), 20, 20)
Human = Callable[[KitchenState], str]


# -- helpers -----------------------------------------------------------------

def pid(layout: Layout, cell: tuple[int, int]) -> int:
    return layout.position_at[cell].id


def place(
    layout: Layout,
    robot: tuple[int, int],
    human: tuple[int, int],
    *,
    robot_held=None,
    human_held=None,
    human_facing=UP,
    objects=None,
) -> KitchenState:
    """A state with the robot (chef `layout.robot`) and the human where the test wants them."""
    chefs = [Chef(human, human_facing, human_held)] * 2
    chefs[layout.robot] = Chef(robot, UP, robot_held)
    return Kitchen(layout).reset()._replace(chefs=tuple(chefs), objects=dict(objects or {}))


def joint(layout: Layout, robot_action: str, human_action: str) -> tuple[str, str]:
    return (robot_action, human_action) if layout.robot == 0 else (human_action, robot_action)


def walker(layout: Layout, target: int, wait: int = 0) -> Human:
    """A scripted human: stands `wait` ticks, then walks to `target` (around the robot if it
    can, else straight into it), interacts once, and then stays there."""
    ticks = {"n": 0, "done": False}

    def act(state: KitchenState) -> str:
        ticks["n"] += 1
        me, robot = state.chefs[layout.human], state.chefs[layout.robot]
        if ticks["n"] <= wait or ticks["done"]:
            return "stay"
        plan = ASTAR.plan(layout, me.cell, me.facing, target, robot.cell) \
            or ASTAR.plan(layout, me.cell, me.facing, target)
        assert plan is not None
        if plan.cost == 0:
            ticks["done"] = True
            return "interact"
        return plan.actions[0]

    return act


def staying(state: KitchenState) -> str:
    return "stay"


def run(
    layout: Layout,
    state: KitchenState,
    robot: RobotExecutor,
    human: Human,
    ticks: int,
    until: Callable[[list], bool] = lambda events: False,
) -> tuple[KitchenState, list, list[tuple[str, str]]]:
    """Play up to `ticks` ticks; returns the last state, all events and (action, status) pairs."""
    kitchen = Kitchen(layout)
    events: list = []
    trace: list[tuple[str, str]] = []
    for _ in range(ticks):
        action = robot.act(state)
        assert action in ACTIONS
        trace.append((action, robot.status))
        res = kitchen.step(state, joint(layout, action, human(state)))
        state = res.state
        events += res.events
        if until(events):
            break
    return state, events, trace


def did(chef: int, kind: EventKind, position: int | None = None) -> Callable[[list], bool]:
    return lambda events: any(
        e.chef == chef and e.kind == kind and (position is None or e.position == position)
        for e in events
    )


# -- goals -------------------------------------------------------------------

def test_goal_kinds_and_validation() -> None:
    assert Goal(destination=(1, 1)).interact is False
    assert Goal(destination=(1, 1), interact=True).interact is True
    assert Goal(targets=(3,)).interact is True
    for bad in ({}, {"targets": (1,), "destination": (1, 1)}):
        with pytest.raises(ValidationError):
            Goal(**bad)
    layout = load_layout("cramped_room")
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    with pytest.raises(ValueError, match="no position 99"):
        robot.set_goal(Goal(targets=(99,)))
    with pytest.raises(ValueError, match="not a free cell"):
        robot.set_goal(Goal(destination=(0, 0)))
    with pytest.raises(ValueError):
        RobotExecutor(layout, ASTAR, 2)


# -- reaching and interacting -------------------------------------------------

@pytest.mark.parametrize("name", ["cramped_room", "easy"])
@pytest.mark.parametrize("planner", [ASTAR, GreedyDFSPlanner()], ids=["astar", "greedy"])
def test_picks_an_onion_from_every_start(name: str, planner) -> None:
    layout = load_layout(name)
    human_cell = layout.starts[layout.human]
    onions = tuple(p.id for p in layout.positions_of("O"))
    for cell in layout.free_cells:
        if cell == human_cell:
            continue
        best = min(c for t in onions
                   if (c := ASTAR.cost(layout, cell, UP, t, human_cell)) is not None)
        robot = RobotExecutor(layout, planner, layout.robot)
        robot.set_goal(Goal(targets=onions, label="get onion"))
        state = place(layout, cell, human_cell, human_facing=(0, 1))  # not facing the robot
        state, events, trace = run(layout, state, robot, staying, best + 5,
                                   did(layout.robot, EventKind.PICKED))
        picked = [e for e in events if e.kind == EventKind.PICKED]
        assert [(e.chef, e.item) for e in picked] == [(layout.robot, "onion")], cell
        assert picked[0].position in onions
        if planner is ASTAR:
            assert len(trace) == best + 1, cell  # the optimal moves, then one interact
        assert trace[-1] == ("interact", "interacting")
        assert state.chefs[layout.robot].held == "onion"
        # Done: it stays until the Manager sets a goal again.
        assert robot.act(state) == "stay" and robot.status == "interacting"


def test_interacts_once_then_retries_when_the_goal_is_set_again() -> None:
    layout = load_layout("cramped_room")
    state = place(layout, (3, 1), (1, 2))
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    goal = Goal(targets=(pid(layout, (4, 1)),))
    robot.set_goal(goal)
    assert robot.act(state) == "right"  # turn to face the dispenser
    state = Kitchen(layout).step(state, joint(layout, "right", "stay")).state
    assert robot.act(state) == "interact"
    assert [robot.act(state) for _ in range(3)] == ["stay"] * 3
    assert robot.status == "interacting"
    robot.set_goal(goal)
    assert robot.act(state) == "interact"


@pytest.mark.parametrize("name", ["cramped_room", "easy", "medium"])
def test_chooses_the_cheapest_target(name: str) -> None:
    layout = load_layout(name)
    human_cell = layout.starts[layout.human]
    dispensers = tuple(p.id for p in layout.positions if p.tile.value in "OTD")
    for cell in layout.free_cells:
        if cell == human_cell:
            continue
        costs = {t: c for t in dispensers
                 if (c := ASTAR.cost(layout, cell, UP, t, human_cell)) is not None}
        for targets in (dispensers, dispensers[::-1]):
            robot = RobotExecutor(layout, ASTAR, layout.robot)
            robot.set_goal(Goal(targets=targets))
            robot.act(place(layout, cell, human_cell))
            assert costs[robot.chosen_target] == min(costs.values()), (cell, targets)


def test_cheapest_of_two_onions_either_order() -> None:
    layout = load_layout("cramped_room")
    left, right = pid(layout, (0, 1)), pid(layout, (4, 1))
    for targets in ((left, right), (right, left)):
        robot = RobotExecutor(layout, ASTAR, layout.robot)
        robot.set_goal(Goal(targets=targets))
        assert robot.act(place(layout, (3, 2), (1, 2))) == "up"
        assert robot.chosen_target == right


def test_keeps_its_target_unless_another_is_much_cheaper() -> None:
    """Hysteresis: no flip-flopping between two targets of about the same cost."""
    layout = load_layout("easy")
    left, right = pid(layout, (0, 2)), pid(layout, (6, 2))  # onions, reached from (1|5, 2)
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(Goal(targets=(left, right)))
    east = (1, 0)

    def at(cell):
        state = place(layout, cell, (3, 4), human_facing=(0, 1))
        chefs = list(state.chefs)
        chefs[layout.robot] = Chef(cell, east)
        return state._replace(chefs=tuple(chefs))

    robot.act(at((3, 2)))  # a tie: the first listed
    assert robot.chosen_target == left
    assert robot.act(at((4, 2))) == "left" and robot.chosen_target == left  # 3 vs 1: keep
    assert robot.act(at((5, 2))) == "interact" and robot.chosen_target == right  # 4 vs 0


# -- usable targets (hand-offs) ---------------------------------------------

def test_usable_rules() -> None:
    layout = load_layout("easy")
    counter, pot = pid(layout, (0, 1)), pid(layout, (3, 0))
    onion, dish, serve = pid(layout, (0, 2)), pid(layout, (0, 4)), pid(layout, (6, 4))
    empty = place(layout, (3, 2), (1, 2))

    def at(objects):
        return empty._replace(objects=objects)

    c, p = (0, 1), (3, 0)
    assert usable(layout, counter, "onion", empty) and not usable(layout, counter, None, empty)
    assert usable(layout, counter, None, at({c: "dish"}))
    assert not usable(layout, counter, "onion", at({c: "dish"}))
    assert usable(layout, onion, None, empty) and not usable(layout, onion, "dish", empty)
    assert usable(layout, dish, None, empty)
    assert usable(layout, pot, "onion", empty)
    assert usable(layout, pot, "onion", at({p: Soup(("onion", "onion"))}))
    assert not usable(layout, pot, "onion", at({p: Soup(("onion",) * 3)}))
    assert not usable(layout, pot, "onion", at({p: Soup(("onion",), 0, 20)}))  # cooking
    assert usable(layout, pot, None, at({p: Soup(("onion",))}))  # start cooking
    assert not usable(layout, pot, None, empty)
    assert not usable(layout, pot, "dish", at({p: Soup(("onion",) * 3, 5, 20)}))
    assert usable(layout, pot, "dish", at({p: READY}))
    assert not usable(layout, pot, READY, at({p: READY}))
    assert usable(layout, serve, READY, empty) and not usable(layout, serve, "onion", empty)


def test_prefers_a_usable_counter_for_a_hand_off() -> None:
    layout = load_layout("cramped_room")
    near, far = (4, 2), (0, 2)  # counters right and left of the room
    targets = (pid(layout, near), pid(layout, far))
    start = (3, 2)
    cases = [
        ("onion", {near: "dish"}, far),   # put: the near counter is taken
        (None, {far: "onion"}, far),       # get: only the far counter has something
        ("onion", {}, near),               # both usable: the cheaper
        ("onion", {near: "dish", far: "dish"}, near),  # none usable: the cheaper anyway
    ]
    for held, objects, expected in cases:
        robot = RobotExecutor(layout, ASTAR, layout.robot)
        robot.set_goal(Goal(targets=targets))
        state = place(layout, start, (1, 1), robot_held=held, objects=objects)
        state, events, _ = run(layout, state, robot, staying, 20,
                               lambda ev: any(e.chef == layout.robot for e in ev))
        assert robot.chosen_target == pid(layout, expected), (held, objects)
        if (held is None) == (expected in objects):
            kind = EventKind.PICKED if held is None else EventKind.PLACED
            assert did(layout.robot, kind, pid(layout, expected))(events)


def test_prefers_the_pot_that_takes_the_ingredient() -> None:
    layout = load_layout("easy")
    top, bottom = pid(layout, (3, 0)), pid(layout, (3, 5))
    state = place(layout, (3, 1), (1, 2), robot_held="onion",
                  objects={(3, 0): Soup(("onion",) * 3, 4, 20)})
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(Goal(targets=(top, bottom)))
    _, events, _ = run(layout, state, robot, staying, 20, did(layout.robot, EventKind.ADDED_TO_POT))
    assert robot.chosen_target == bottom
    assert did(layout.robot, EventKind.ADDED_TO_POT, bottom)(events)


# -- the human in the way ----------------------------------------------------

def test_replans_when_the_human_steps_into_the_path() -> None:
    layout = load_layout("cramped_room")
    kitchen = Kitchen(layout)
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    onion = pid(layout, (0, 1))  # reached only from (1, 1), facing left
    robot.set_goal(Goal(targets=(onion,)))
    state = place(layout, (3, 1), (1, 2))
    assert robot.act(state) == "left"
    state = kitchen.step(state, joint(layout, "left", "up")).state  # the human takes (1, 1)
    assert state.chefs[layout.human].cell == (1, 1)
    assert robot.act(state) == "stay" and robot.status == "blocked"
    state = kitchen.step(state, joint(layout, "stay", "down")).state  # and leaves again
    _, events, trace = run(layout, state, robot, staying, 5, did(layout.robot, EventKind.PICKED))
    assert [a for a, _ in trace] == ["left", "interact"]
    assert did(layout.robot, EventKind.PICKED, onion)(events)


def test_waits_behind_a_human_standing_in_the_corridor() -> None:
    """Hard layout: the human stands in the top corridor, between the robot and the onions."""
    layout = load_layout("hard")
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(Goal(targets=(pid(layout, (1, 5)),), label="get onion"))
    state = place(layout, (6, 1), (2, 1))
    state, events, trace = run(layout, state, robot, staying, 20)
    assert not any(e.kind == EventKind.PICKED for e in events)
    assert {s for _, s in trace} <= {"blocked", "yielding"}
    # It waits, and it waits out of the corridor: in the side pocket to the pot, which
    # leaves the human the way to the tomatoes, the dishes and the serving window.
    assert trace[-1] == ("stay", "blocked")
    assert state.chefs[layout.robot].cell not in critical_cells(layout)
    assert state.chefs[layout.robot].cell[0] == 4


HARD_PASSES = [
    # robot start, robot target, human start, human target, human holds, human waits first
    ((6, 1), (1, 5), (2, 1), (7, 5), None, 6),    # human stands, then walks for the tomatoes
    ((6, 1), (1, 5), (2, 1), (8, 1), READY, 6),   # ... or to the serving window
    ((6, 1), (1, 5), (1, 3), (7, 5), None, 0),    # human comes up the onion corridor
    ((6, 1), (1, 5), (1, 3), (8, 1), READY, 0),
    ((2, 1), (1, 5), (1, 2), (7, 5), None, 0),    # robot retreats along the corridor
    ((3, 1), (1, 5), (2, 1), (7, 5), None, 0),    # human right next to the robot
    ((2, 1), (7, 5), (7, 3), (1, 5), None, 0),    # mirrored: robot wants the tomatoes
]


@pytest.mark.parametrize("case", HARD_PASSES, ids=[f"{c[0]}->{c[1]} vs {c[2]}->{c[3]}"
                                                  for c in HARD_PASSES])
def test_yields_in_the_one_wide_corridor_so_both_get_through(case) -> None:
    r_start, r_target, h_start, h_target, h_held, wait = case
    layout = load_layout("hard")
    rt, ht = pid(layout, r_target), pid(layout, h_target)
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(Goal(targets=(rt,)))
    human_kind = EventKind.DELIVERED if h_held is not None else EventKind.PICKED

    def both(events: list) -> bool:
        return did(layout.robot, EventKind.PICKED, rt)(events) \
            and did(layout.human, human_kind, ht)(events)

    state = place(layout, r_start, h_start, human_held=h_held)
    state, events, trace = run(layout, state, robot, walker(layout, ht, wait), 30 + wait, both)
    assert both(events), trace
    assert "yielding" in {s for _, s in trace}


def test_idle_robot_steps_off_a_critical_cell_next_to_the_human() -> None:
    layout = load_layout("hard")
    critical = set(critical_cells(layout))
    robot = RobotExecutor(layout, ASTAR, layout.robot)  # no goal: idle
    tomato = pid(layout, (7, 5))
    state = place(layout, (3, 1), (2, 1), human_facing=(1, 0))
    state, events, trace = run(layout, state, robot, walker(layout, tomato, wait=8), 40,
                               did(layout.human, EventKind.PICKED, tomato))
    assert did(layout.human, EventKind.PICKED, tomato)(events)
    assert trace[0][1] == "yielding"
    assert state.chefs[layout.robot].cell not in critical
    assert trace[-1] == ("stay", "idle")


def test_idle_robot_out_of_the_way_stays() -> None:
    layout = load_layout("cramped_room")
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    state = place(layout, (3, 1), (1, 2))
    _, _, trace = run(layout, state, robot, staying, 10)
    assert trace == [("stay", "idle")] * 10


def test_two_robots_do_not_livelock() -> None:
    """Two executors crossing in the cramped room (mirrored dodging, same-cell collisions)."""
    layout = load_layout("cramped_room")
    kitchen = Kitchen(layout)
    a = RobotExecutor(layout, ASTAR, 0, seed=1)
    b = RobotExecutor(layout, ASTAR, 1, seed=2)
    a.set_goal(Goal(targets=(pid(layout, (4, 1)),)))
    b.set_goal(Goal(targets=(pid(layout, (0, 1)),)))
    state = kitchen.reset()._replace(chefs=(Chef((1, 1), UP), Chef((3, 1), UP)))
    picked: set[int] = set()
    for _ in range(30):
        res = kitchen.step(state, (a.act(state), b.act(state)))
        state = res.state
        picked |= {e.chef for e in res.events if e.kind == EventKind.PICKED}
        if picked == {0, 1}:
            break
    assert picked == {0, 1}


# -- unreachable and destination goals ------------------------------------------

def test_unreachable_target_stays() -> None:
    layout = load_layout("hard")
    table = cost_table(layout)
    corner = next(p.id for p in layout.positions if not table.goal_states(p.id))
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(Goal(targets=(corner,)))
    state = place(layout, (6, 1), (2, 1))
    _, _, trace = run(layout, state, robot, staying, 5)
    assert trace == [("stay", "unreachable")] * 5
    assert robot.chosen_target is None


def test_unreachable_across_a_divided_kitchen() -> None:
    layout = load_layout("forced_coordination")  # two halves joined only by counters
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    me = layout.starts[layout.robot]
    table = cost_table(layout)
    other_side = next(c for c in layout.free_cells if table.distance(me, c) is None)
    far = next(p.id for p in layout.positions  # a station only the other half reaches
               if p.tile.value != "X" and table.goal_states(p.id)
               and table.cell_cost(me, p.id) is None)
    state = place(layout, me, layout.starts[layout.human])
    for goal in (Goal(destination=other_side), Goal(targets=(far,))):
        robot.set_goal(goal)
        assert robot.act(state) == "stay" and robot.status == "unreachable"


@pytest.mark.parametrize("name", ["cramped_room", "easy", "hard"])
def test_destination_goal_stops_on_the_cell(name: str) -> None:
    layout = load_layout(name)
    table = cost_table(layout)
    human_cell = layout.starts[layout.human]
    start = layout.starts[layout.robot]
    for dest in layout.free_cells:
        if dest in (human_cell, start):
            continue
        robot = RobotExecutor(layout, ASTAR, layout.robot)
        robot.set_goal(Goal(destination=dest, label="move"))
        state = place(layout, start, human_cell, human_facing=(0, 1))
        state, events, trace = run(layout, state, robot, staying, 40)
        if name == "hard" and state.chefs[layout.robot].cell != dest:
            # The human walls off part of the corridor: the robot waits.
            assert trace[-1] == ("stay", "blocked")
            continue
        assert state.chefs[layout.robot].cell == dest
        assert trace[-1] == ("stay", "arrived")
        assert not any(e.chef == layout.robot and e.kind != EventKind.BLOCKED for e in events)
        moves = next(i for i, (_, s) in enumerate(trace) if s == "arrived")
        if name != "hard":
            assert moves == table.distance(start, dest)


def test_a_human_standing_and_facing_the_robot_is_not_pushing_for_long() -> None:
    """States cannot tell standing from pushing: the robot makes room at most once."""
    layout = load_layout("easy")
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(Goal(destination=(4, 2)))
    state = place(layout, (2, 3), (4, 3), human_facing=UP)  # facing (4, 2)
    state, _, trace = run(layout, state, robot, staying, 40)
    assert state.chefs[layout.robot].cell == (4, 2)
    assert [s for _, s in trace].count("yielding") <= 4
    assert trace[-10:] == [("stay", "arrived")] * 10


# -- never raises, always legal ----------------------------------------------

def random_goal(rng: random.Random, layout: Layout) -> Goal | None:
    roll = rng.random()
    if roll < 0.1:
        return None
    if roll < 0.3:
        return Goal(destination=rng.choice(layout.free_cells))
    ids = [p.id for p in layout.positions]
    return Goal(targets=tuple(rng.sample(ids, rng.randint(1, 3))), interact=rng.random() < 0.9)


def check_tick(layout: Layout, robot: RobotExecutor, state: KitchenState) -> str:
    action = robot.act(state)
    assert action in ACTIONS and robot.status in STATUSES
    if action in DIRECTION_OF:  # it never walks into the human
        (x, y), (dx, dy) = state.chefs[layout.robot].cell, DIRECTION_OF[action]
        assert (x + dx, y + dy) != state.chefs[layout.human].cell
    return action


@pytest.mark.parametrize("name", builtin_layout_names())
def test_random_play_is_always_legal(name: str) -> None:
    layout = load_layout(name)
    kitchen = Kitchen(layout)
    for seed in range(3):
        rng = random.Random(seed)
        robot = RobotExecutor(layout, rng.choice([ASTAR, GreedyDFSPlanner()]), layout.robot,
                              seed=seed)
        state = kitchen.reset()
        for tick in range(300):
            if tick % 25 == 0 or robot.status in ("interacting", "arrived", "unreachable"):
                robot.set_goal(random_goal(rng, layout))
            action = check_tick(layout, robot, state)
            state = kitchen.step(state, joint(layout, action, rng.choice(ACTIONS))).state


ITEMS = st.sampled_from([None, "onion", "tomato", "dish", READY, Soup(("onion",))])


@st.composite
def scenes(draw):
    name = draw(st.sampled_from(builtin_layout_names()))
    layout = load_layout(name)
    cells = draw(st.lists(st.sampled_from(layout.free_cells), min_size=2, max_size=2,
                          unique=True))
    facings = draw(st.lists(st.sampled_from(DIRECTIONS), min_size=2, max_size=2))
    held = draw(st.lists(ITEMS, min_size=2, max_size=2))
    objects = {}
    for p in layout.positions:
        if p.tile.value == "X" and draw(st.integers(0, 4)) == 0:
            objects[p.cell] = draw(ITEMS.filter(lambda i: i is not None))
        elif p.tile.value == "P":
            n = draw(st.integers(0, 3))
            if n:
                objects[p.cell] = Soup(("onion",) * n, draw(st.sampled_from([-1, 0, 5, 20])), 20)
    chefs = tuple(Chef(c, f, h) for c, f, h in zip(cells, facings, held, strict=True))
    state = Kitchen(layout).reset()._replace(chefs=chefs, objects=objects)
    ids = [p.id for p in layout.positions]
    goal = draw(st.one_of(
        st.none(),
        st.builds(lambda t: Goal(targets=tuple(t)),
                  st.lists(st.sampled_from(ids), min_size=1, max_size=4)),
        st.builds(lambda c: Goal(destination=c), st.sampled_from(layout.free_cells)),
    ))
    humans = draw(st.lists(st.sampled_from(ACTIONS), min_size=12, max_size=12))
    return layout, state, goal, humans


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_any_state_any_goal_gives_a_legal_action(scene) -> None:
    layout, state, goal, humans = scene
    kitchen = Kitchen(layout)
    robot = RobotExecutor(layout, ASTAR, layout.robot)
    robot.set_goal(goal)
    for human in humans:
        action = check_tick(layout, robot, state)
        state = kitchen.step(state, joint(layout, action, human)).state
