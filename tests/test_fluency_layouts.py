"""Teaming fluency (HRT-ML's layout-difficulty metric) and the built-in layouts."""

from __future__ import annotations

import json
import tomllib
from collections import deque
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import networkx as nx
import pytest

from hrtml_core.kitchen import Kitchen, Layout, builtin_layout_names, load_layout
from hrtml_core.kitchen.actions import ACTION_OF, DIRECTION_OF
from hrtml_core.kitchen.fluency import critical_cells, fluency, free_cell_graph
from hrtml_core.kitchen.layout_overcooked import parse_overcooked

HRTML_LAYOUTS = ("easy", "medium", "hard")
CLASSIC_LAYOUTS = {  # name -> seed of its golden trajectory
    "cramped_room": 1,
    "asymmetric_advantages": 2,
    "coordination_ring": 3,
    "forced_coordination": 4,
    "counter_circuit": 5,
}
GOLDEN = Path(__file__).parent / "data" / "golden"
STATIONS = "POTDS"
NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def grid_layout(name: str, rows: list[str]) -> Layout:
    """A Layout straight from grid rows: digits become floor, starts found from them."""
    starts = [next((x, y) for y, row in enumerate(rows) for x, ch in enumerate(row) if ch == d)
              for d in "12"]
    terrain = tuple(row.replace("1", " ").replace("2", " ") for row in rows)
    return Layout(name=name, terrain=terrain, starts=(starts[0], starts[1]), orders=())


def raw_toml(name: str) -> dict:
    text = (resources.files("hrtml_core.layouts") / f"{name}.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def grid_rows(name: str) -> list[str]:
    return [row for row in raw_toml(name)["grid"].split("\n") if row.strip()]


def free_cells_of(rows: list[str]) -> SimpleNamespace:
    """A duck-typed stand-in: only `.free_cells`."""
    return SimpleNamespace(free_cells=tuple(
        (x, y) for y, row in enumerate(rows) for x, ch in enumerate(row) if ch == " "))


# ------------------------------------------------------------ the metric ----

def test_corridor_middle_cells_are_critical():
    rows = ["XXXXXXX",
            "X     X",
            "XXXXXXX"]
    assert critical_cells(free_cells_of(rows)) == ((2, 1), (3, 1), (4, 1))
    assert fluency(free_cells_of(rows)) == pytest.approx(2 / 5)


def test_open_room_has_no_critical_cells():
    rows = ["XXXXX",
            "X   X",
            "X   X",
            "X   X",
            "XXXXX"]
    assert critical_cells(free_cells_of(rows)) == ()
    assert fluency(free_cells_of(rows)) == 1.0


def test_ring_has_no_critical_cells_but_a_tail_does():
    ring = ["XXXXX",
            "X   X",
            "X X X",
            "X   X",
            "XXXXX"]
    assert critical_cells(free_cells_of(ring)) == ()
    assert fluency(free_cells_of(ring)) == 1.0
    tailed = ["XXXXXXX",
              "X     X",  # the tail (4, 1), (5, 1) hangs off the ring at (3, 1)
              "X X XXX",
              "X   XXX",
              "XXXXXXX"]
    assert critical_cells(free_cells_of(tailed)) == ((3, 1), (4, 1))
    assert fluency(free_cells_of(tailed)) == pytest.approx(8 / 10)


def test_critical_cells_are_row_major_and_diagonals_do_not_connect():
    rows = ["XXXXX",
            "X  XX",
            "XX  X",
            "XXX X",
            "XXXXX"]
    # A staircase (1,1)-(2,1)-(2,2)-(3,2)-(3,3): its diagonal neighbours are not
    # joined, so it is a plain path of 4 edges whose 3 inner cells are critical.
    assert critical_cells(free_cells_of(rows)) == ((2, 1), (2, 2), (3, 2))
    assert free_cell_graph(free_cells_of(rows)).number_of_edges() == 4


def test_fluency_of_a_layout_and_of_an_empty_kitchen():
    layout = grid_layout("tiny", ["XXXX", "X12X", "XXXX"])
    assert critical_cells(layout) == ()
    assert fluency(layout) == 1.0
    with pytest.raises(ValueError, match="without free cells"):
        fluency(SimpleNamespace(free_cells=()))


# --------------------------------------------------------- built-in files ----

def test_builtin_names():
    assert set(builtin_layout_names()) >= {"tutorial", *HRTML_LAYOUTS, *CLASSIC_LAYOUTS}


@pytest.mark.parametrize("name", ["tutorial", *HRTML_LAYOUTS, *CLASSIC_LAYOUTS])
def test_loader_agrees_with_the_raw_grid(name):
    layout = load_layout(name)
    direct = grid_layout(name, grid_rows(name))
    assert layout.terrain == direct.terrain
    assert layout.starts == direct.starts
    assert critical_cells(layout) == critical_cells(direct)
    assert layout.description.strip()


@pytest.mark.parametrize(("name", "percent"), [("easy", 64.29), ("medium", 44.44),
                                               ("hard", 20.00)])
def test_hrtml_fluency(name, percent):
    assert round(fluency(load_layout(name)) * 100, 2) == percent


@pytest.mark.parametrize("name", ["tutorial", *HRTML_LAYOUTS, *CLASSIC_LAYOUTS])
def test_every_station_is_reachable(name):
    layout = load_layout(name)
    free = set(layout.free_cells)
    for pos in layout.positions:
        if pos.tile.value in STATIONS:
            assert any((pos.x + dx, pos.y + dy) in free for dx, dy in NEIGHBOURS), pos


@pytest.mark.parametrize("name", ["tutorial", *HRTML_LAYOUTS, "cramped_room",
                                  "coordination_ring", "counter_circuit"])
def test_free_space_is_one_component(name):
    assert nx.is_connected(free_cell_graph(load_layout(name)))


def test_split_classics_are_split_by_design():
    # Overcooked-AI's asymmetric_advantages and forced_coordination give each chef a room.
    for name in ("asymmetric_advantages", "forced_coordination"):
        layout = load_layout(name)
        graph = free_cell_graph(layout)
        assert nx.number_connected_components(graph) == 2
        assert not nx.has_path(graph, *layout.starts)


@pytest.mark.parametrize("name", ["tutorial", *HRTML_LAYOUTS])
def test_hrtml_settings(name):
    layout = load_layout(name)
    assert layout.trial.ticks == 240 and layout.trial.tick_seconds == 0.25
    assert layout.rules.partial_credit and layout.rules.order_mode == "queue"
    assert layout.rules.soup_cook_time(layout.orders[0].ingredients) == 20
    assert [o.value for o in layout.orders] == [53]
    assert raw_toml(name)["chefs"]["robot"] == 1
    if name != "tutorial":
        assert 6 <= layout.width <= 9 and 4 <= layout.height <= 6


def test_easy_and_medium_are_onion_soup_and_hard_mixes_onion_and_tomato():
    for name in ("tutorial", "easy", "medium"):
        assert [o.ingredients for o in load_layout(name).orders] == [("onion",) * 3]
    hard = load_layout("hard")
    assert [sorted(o.ingredients) for o in hard.orders] == [["onion", "onion", "tomato"]]
    assert hard.ingredients_available == {"onion", "tomato"}


def test_hrtml_layouts_get_harder():
    easy, medium, hard = (fluency(load_layout(n)) for n in HRTML_LAYOUTS)
    assert easy > medium > hard


@pytest.mark.parametrize("name", CLASSIC_LAYOUTS)
def test_classics_match_overcooked_ai(name):
    golden = GOLDEN / f"{name}-seed{CLASSIC_LAYOUTS[name]}.json"
    if not golden.is_file():
        pytest.skip(f"no golden file {golden}")
    reference = parse_overcooked(json.loads(golden.read_text())["layout_file"], f"{name}.layout")
    native = load_layout(name)
    for attr in ("terrain", "starts", "orders", "rules", "trial", "robot"):
        assert getattr(native, attr) == getattr(reference, attr), attr
    assert raw_toml(name)["chefs"]["robot"] == 1
    recipes = [("onion",) * 3, ("onion", "tomato"), ("tomato",) * 3, ("onion", "onion")]
    for recipe in recipes:
        assert native.rules.soup_cook_time(recipe) == reference.rules.soup_cook_time(recipe)


def test_counter_circuit_settings():
    layout = load_layout("counter_circuit")
    assert {o.recipe: (o.value, o.bonus) for o in layout.orders} == {
        ("onion", "tomato", "tomato"): (21 + 2 * 13, False),
        ("onion", "onion", "tomato"): (2 * 21 + 13, False),
        ("onion", "tomato"): (21 + 13, True),
    }
    assert layout.rules.soup_cook_time(("onion", "onion", "tomato")) == 2 * 15 + 7
    assert layout.rules.order_bonus == 2 and layout.trial.ticks == 400


# ---------------------------------------------------------------- playable ----

def serial_soups(name: str) -> int:
    """Soups chef 0 serves alone within the trial, chef 1 only stepping out of the way.

    Each subtask: a joint breadth-first search takes chef 0 next to the nearest
    station (chef 1 may move aside), then a turn and an interact. A lower bound
    on what a team can do.
    """
    layout = load_layout(name)
    kitchen = Kitchen(layout)
    state = kitchen.reset()
    free = set(layout.free_cells)
    pot = layout.positions_of("P")[0].cell
    moves = [*DIRECTION_OF.items(), ("stay", (0, 0))]

    def nxt(cell, d):
        n = (cell[0] + d[0], cell[1] + d[1])
        return n if n in free else cell

    def stations(tile):
        return [pot] if tile == "P" else [p.cell for p in layout.positions_of(tile)]

    def run(state, tile):
        # Cells from which a station of this kind can be faced, with the facing.
        targets = {}
        for x, y in stations(tile):
            for d in DIRECTION_OF.values():
                if (x - d[0], y - d[1]) in free:
                    targets.setdefault((x - d[0], y - d[1]), d)
        start = (state.chefs[0].cell, state.chefs[1].cell)
        prev, queue, goal = {start: None}, deque([start]), None
        while queue:
            here = queue.popleft()
            if here[0] in targets:
                goal = here
                break
            for a0, d0 in moves:
                for a1, d1 in moves:
                    n0, n1 = nxt(here[0], d0), nxt(here[1], d1)
                    if n0 != n1 and (n0, n1) != (here[1], here[0]) and (n0, n1) not in prev:
                        prev[(n0, n1)] = (here, (a0, a1))
                        queue.append((n0, n1))
        assert goal is not None, f"{name}: no way to a {tile}"
        path = []
        while prev[goal]:
            goal, action = prev[goal]
            path.append(action)
        for action in reversed(path):
            state = kitchen.step(state, action).state
        facing = ACTION_OF[targets[state.chefs[0].cell]]
        for action in ((facing, "stay"), ("interact", "stay")):
            state = kitchen.step(state, action).state
        return state

    soups = 0
    ingredient_tile = {"onion": "O", "tomato": "T"}
    while True:
        for ingredient in layout.orders[0].ingredients:
            state = run(state, ingredient_tile[ingredient])
            state = run(state, "P")
        state = run(state, "P")  # start cooking
        state = run(state, "D")
        while not state.objects[pot].is_ready:
            state = kitchen.step(state, ("stay", "stay")).state
        state = run(state, "P")
        state = run(state, "S")
        if state.timestep > layout.trial.ticks:
            return soups
        soups += 1
        assert state.served == soups


@pytest.mark.parametrize(("name", "at_least"), [("tutorial", 3), ("easy", 3), ("medium", 3),
                                                ("hard", 2)])
def test_one_chef_alone_serves_several_soups(name, at_least):
    assert serial_soups(name) >= at_least
