"""Planners and cost tables: optimality, legality, unreachability, obstacles, plugins."""

from __future__ import annotations

from collections import deque

import pytest
from hrtml_plugins.planners import AStarPlanner, GreedyDFSPlanner
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from hrtml_core.kitchen.actions import DIRECTIONS
from hrtml_core.kitchen.layout import Layout
from hrtml_core.planning import Plan, Planner, build_cost_table, cost_table, replay_moves
from hrtml_core.testing import CHECK_LAYOUTS, check_planner

ASTAR = AStarPlanner()
GREEDY = GreedyDFSPlanner()
MOVE = {"up": (0, -1), "down": (0, 1), "left": (-1, 0), "right": (1, 0)}


# -- an independent reference: forward BFS over (cell, facing) ---------------

def plain_bfs(layout: Layout, start, facing, target: int, avoid=None) -> int | None:
    tx, ty = layout.positions[target].x, layout.positions[target].y
    rows = layout.terrain

    def free(x: int, y: int) -> bool:
        return 0 <= y < len(rows) and 0 <= x < len(rows[0]) and rows[y][x] == " " \
            and (x, y) != avoid

    seen = {(start, facing): 0}
    queue = deque([(start, facing)])
    while queue:
        (x, y), f = s = queue.popleft()
        if (x + f[0], y + f[1]) == (tx, ty):
            return seen[s]
        for d in MOVE.values():
            nx, ny = x + d[0], y + d[1]
            nxt = ((nx, ny) if free(nx, ny) else (x, y), d)
            if nxt not in seen:
                seen[nxt] = seen[s] + 1
                queue.append(nxt)
    return None


# -- random layouts -----------------------------------------------------------

@st.composite
def layouts(draw, min_size: int = 4, max_w: int = 9, max_h: int = 8) -> Layout:
    """A counter border, random floor/counters inside, P D S O placed on border or inside."""
    w = draw(st.integers(min_size, max_w))
    h = draw(st.integers(min_size, max_h))
    p_floor = draw(st.floats(0.4, 0.95))
    grid = [["X"] * w for _ in range(h)]
    for y in range(1, h - 1):
        for x in range(1, w - 1):
            grid[y][x] = " " if draw(st.floats(0, 1)) < p_floor else "X"
    spots = [(x, y) for y in range(h) for x in range(w)]
    for ch in "PDSO" + draw(st.text(alphabet="PDSOT", max_size=3)):
        x, y = draw(st.sampled_from(spots))
        grid[y][x] = ch
    free = [(x, y) for y in range(h) for x in range(w) if grid[y][x] == " "]
    assume(free)
    a, b = draw(st.sampled_from(free)), draw(st.sampled_from(free))
    return Layout(name="t", terrain=tuple("".join(r) for r in grid), starts=(a, b), orders=())


@st.composite
def queries(draw, with_avoid: bool = False):
    layout = draw(layouts())
    start = draw(st.sampled_from(layout.free_cells))
    facing = draw(st.sampled_from(DIRECTIONS))
    target = draw(st.integers(0, len(layout.positions) - 1))
    avoid = None
    if with_avoid:
        others = [c for c in layout.free_cells if c != start]
        assume(others)
        avoid = draw(st.sampled_from(others))
    return layout, start, facing, target, avoid


def assert_legal(layout: Layout, plan: Plan, start, facing, target: int, avoid=None) -> None:
    assert plan.cost == len(plan.actions)
    assert set(plan.actions) <= set(MOVE)
    visited = replay_moves(layout, start, facing, plan.actions, avoid)
    assert all(layout.is_free(c) and c != avoid for c, _ in visited)
    cell, f = visited[-1]
    assert (cell, f) == (plan.end, plan.facing)
    assert (cell[0] + f[0], cell[1] + f[1]) == layout.positions[target].cell


SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(queries())
def test_astar_cost_equals_table_and_plain_bfs(q) -> None:
    layout, start, facing, target, _ = q
    expected = plain_bfs(layout, start, facing, target)
    assert cost_table(layout).cost(start, facing, target) == expected
    plan = ASTAR.plan(layout, start, facing, target)
    assert (None if plan is None else plan.cost) == expected
    assert ASTAR.cost(layout, start, facing, target) == expected


@SETTINGS
@given(queries(with_avoid=True))
def test_plans_are_legal_and_avoid_the_other_chef(q) -> None:
    layout, start, facing, target, avoid = q
    expected = plain_bfs(layout, start, facing, target, avoid)
    a = ASTAR.plan(layout, start, facing, target, avoid)
    g = GREEDY.plan(layout, start, facing, target, avoid)
    assert (a is None) == (g is None) == (expected is None)
    if a is not None and g is not None:
        assert a.cost == expected
        assert g.cost >= a.cost
        assert_legal(layout, a, start, facing, target, avoid)
        assert_legal(layout, g, start, facing, target, avoid)


@SETTINGS
@given(queries())
def test_greedy_is_legal_and_never_beats_astar(q) -> None:
    layout, start, facing, target, _ = q
    a = ASTAR.plan(layout, start, facing, target)
    g = GREEDY.plan(layout, start, facing, target)
    assert (a is None) == (g is None)
    if a is not None and g is not None:
        assert_legal(layout, g, start, facing, target)
        assert g.cost >= a.cost
        assert GREEDY.cost(layout, start, facing, target) == g.cost


@SETTINGS
@given(layouts(), st.data())
def test_walled_off_station_is_unreachable_for_all(layout: Layout, data) -> None:
    # Wall in a station inside the room (or use a border corner, never reachable).
    rows = [list(r) for r in layout.terrain]
    w, h = layout.width, layout.height
    if w >= 5 and h >= 5 and data.draw(st.booleans()):
        x, y = data.draw(st.integers(2, w - 3)), data.draw(st.integers(2, h - 3))
        for dx, dy in DIRECTIONS:
            rows[y + dy][x + dx] = "X"
    else:
        x, y = data.draw(st.sampled_from([(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)]))
    rows[y][x] = data.draw(st.sampled_from("PDSO"))
    terrain = tuple("".join(r) for r in rows)
    free = [(cx, cy) for cy, r in enumerate(terrain) for cx, ch in enumerate(r) if ch == " "]
    assume(free)
    walled = Layout(name="walled", terrain=terrain, starts=(free[0], free[-1]), orders=())
    target = walled.position_at[(x, y)].id
    table = cost_table(walled)
    for start in free:
        facing = data.draw(st.sampled_from(DIRECTIONS))
        assert table.cost(start, facing, target) is None
        assert table.cell_cost(start, target) is None
        assert ASTAR.plan(walled, start, facing, target) is None
        assert GREEDY.plan(walled, start, facing, target) is None
        assert ASTAR.cost(walled, start, facing, target) is None


# -- fixed cases --------------------------------------------------------------

CRAMPED = CHECK_LAYOUTS[0]  # XXPXX / O   O / X   X / XDXSX


def test_already_facing_is_free_and_adjacent_is_one_turn() -> None:
    dish = CRAMPED.position_at[(1, 3)].id
    for planner in (ASTAR, GREEDY):
        assert planner.plan(CRAMPED, (1, 2), (0, 1), dish) == Plan((), 0, (1, 2), (0, 1))
        assert planner.plan(CRAMPED, (1, 2), (0, -1), dish) == Plan(("down",), 1, (1, 2), (0, 1))


def test_avoid_forces_a_detour() -> None:
    # From (1,1) to the pot at (2,0) the only goal cell is (2,1); block it: unreachable.
    pot = CRAMPED.position_at[(2, 0)].id
    assert ASTAR.plan(CRAMPED, (1, 1), (0, -1), pot).cost == 2
    assert ASTAR.plan(CRAMPED, (1, 1), (0, -1), pot, avoid=(2, 1)) is None
    assert GREEDY.plan(CRAMPED, (1, 1), (0, -1), pot, avoid=(2, 1)) is None
    # Serving window (3,3) from (1,2) with the other chef on (2,2): go round through row 1.
    serve = CRAMPED.position_at[(3, 3)].id
    plan = ASTAR.plan(CRAMPED, (1, 2), (0, -1), serve, avoid=(2, 2))
    assert plan is not None and plan.cost == 4
    assert (2, 2) not in {c for c, _ in replay_moves(CRAMPED, (1, 2), (0, -1), plan.actions)}


def test_planners_are_deterministic() -> None:
    layout = CHECK_LAYOUTS[3]
    for planner in (ASTAR, GREEDY):
        for target in range(len(layout.positions)):
            assert planner.plan(layout, (1, 1), (0, 1), target) == planner.plan(
                layout, (1, 1), (0, 1), target
            )


@pytest.mark.parametrize("planner,optimal", [(ASTAR, True), (GREEDY, False)])
def test_conformance_checks_pass(planner: Planner, optimal: bool) -> None:
    assert check_planner(planner, optimal=optimal) > 0


def test_conformance_check_catches_a_bad_planner() -> None:
    class Lazy:
        name = "lazy"

        def plan(self, layout, start, facing, target, avoid=None):
            return Plan((), 0, start, facing)

        def cost(self, layout, start, facing, target, avoid=None):
            return 0

    with pytest.raises(AssertionError, match="lazy"):
        check_planner(Lazy())


def test_greedy_small_budget_still_finds_a_plan() -> None:
    layout = CHECK_LAYOUTS[3]
    tight = GreedyDFSPlanner(budget=1)
    for target in range(len(layout.positions)):
        exact = ASTAR.cost(layout, (1, 1), (0, 1), target)
        plan = tight.plan(layout, (1, 1), (0, 1), target)
        assert (plan is None) == (exact is None)
        if plan is not None:
            assert_legal(layout, plan, (1, 1), (0, 1), target)
    with pytest.raises(ValueError):
        GreedyDFSPlanner(budget=0)


def test_bad_queries_raise() -> None:
    with pytest.raises(ValueError, match="not a free cell"):
        ASTAR.plan(CRAMPED, (0, 0), (0, 1), 0)
    with pytest.raises(KeyError, match="ids run from 0"):
        cost_table(CRAMPED).cost((1, 1), (0, 1), 999)
    with pytest.raises(ValueError):
        Plan(("up",), 0, (1, 1), (0, -1))


# -- cost tables --------------------------------------------------------------

def test_cost_table_is_shared_and_fast() -> None:
    copy = Layout(name="other", terrain=CRAMPED.terrain, starts=CRAMPED.starts, orders=())
    assert cost_table(CRAMPED) is cost_table(copy)
    assert build_cost_table(CRAMPED) is not cost_table(CRAMPED)
    assert cost_table(CRAMPED).build_seconds < 0.05


def test_cost_table_distance_between_and_goals() -> None:
    table = cost_table(CRAMPED)
    assert table.distance((1, 1), (3, 2)) == 3
    assert table.distance((2, 2), (2, 2)) == 0
    pot = CRAMPED.position_at[(2, 0)].id
    serve = CRAMPED.position_at[(3, 3)].id
    assert table.goal_states(pot) == (((2, 1), (0, -1)),)
    # From facing the pot at (2,1): right, down (turn) to face the window from (3,2).
    assert table.between(pot, serve) == 2
    assert table.between(pot, pot) == 0
    walled = CHECK_LAYOUTS[2]
    isolated = walled.position_at[(5, 1)].id  # serving window, reachable only from (4,1)
    pot2 = walled.position_at[(4, 3)].id
    assert cost_table(walled).between(isolated, pot2) is None
    assert cost_table(walled).distance((1, 1), (4, 1)) is None


try:
    from hrtml_core.kitchen import load_layout

    CLASSIC = [
        load_layout(n)
        for n in ("cramped_room", "asymmetric_advantages", "coordination_ring",
                  "forced_coordination", "counter_circuit")
    ]
except Exception:  # noqa: BLE001 - the layout files land with the kitchen
    CLASSIC = []


@pytest.mark.skipif(not CLASSIC, reason="classic layouts not available")
def test_classic_layouts_build_fast_and_pass_conformance() -> None:
    for layout in CLASSIC:
        assert build_cost_table(layout).build_seconds < 0.05, layout.name
    assert check_planner(ASTAR, CLASSIC, optimal=True, starts_per_target=2) > 0
    assert check_planner(GREEDY, CLASSIC, starts_per_target=2) > 0


# -- the real kitchen -------------------------------------------------------

def test_plans_replay_in_the_kitchen() -> None:
    kitchen_mod = pytest.importorskip("hrtml_core.kitchen")
    if not hasattr(kitchen_mod, "Kitchen"):
        pytest.skip("kitchen not available")
    from hrtml_core.kitchen import Chef, Kitchen

    replayed = 0
    for layout in (*CHECK_LAYOUTS, *CLASSIC):
        kitchen = Kitchen(layout)
        state0 = kitchen.reset()
        free = layout.free_cells
        for i, start in enumerate(free):
            other = free[(i * 7 + 3) % len(free)]
            if other == start:
                continue  # the other chef needs a cell of its own
            for target in range(0, len(layout.positions), 3):
                for planner in (ASTAR, GREEDY):
                    plan = planner.plan(layout, start, (0, -1), target, avoid=other)
                    if plan is None:
                        continue
                    state = state0._replace(chefs=(Chef(start, (0, -1)), Chef(other, (0, -1))))
                    for action in plan.actions:
                        state = kitchen.step(state, (action, "stay")).state
                    assert (state.chefs[0].cell, state.chefs[0].facing) == (plan.end, plan.facing)
                    assert state.chefs[1].cell == other
                    replayed += 1
    assert replayed > 100


# -- plugins ------------------------------------------------------------------

def test_planners_are_registered_as_plugins() -> None:
    plugins = pytest.importorskip("hrtml_core.plugins")
    pm = plugins.get_plugin_manager(load_entry_points=False)
    reg = pm.registry("planner")
    assert {"astar", "greedy-dfs"} <= set(reg.names())
    for name in ("astar", "greedy-dfs"):
        planner = reg.get(name)()
        assert isinstance(planner, Planner) and planner.name == name
