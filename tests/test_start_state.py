"""Overcooked-AI layouts with a `start_state` load; a bad one is a one-line LayoutError."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen import Kitchen, load_layout
from hrtml_core.kitchen.actions import LEFT, UP
from hrtml_core.kitchen.layout_overcooked import parse_overcooked
from hrtml_core.kitchen.state import Soup

TUTORIAL_1 = Path(__file__).parent / "data" / "tutorial_1.layout"


def test_tutorial_1_starts_with_its_soup() -> None:
    layout = load_layout(TUTORIAL_1)
    state = Kitchen(layout).reset()
    assert [(c.cell, c.facing, c.held) for c in state.chefs] == [
        ((4, 3), LEFT, None), ((4, 1), UP, None)]
    assert state.objects == {(2, 2): Soup(("onion", "onion"))}
    assert [(o.recipe, o.value) for o in layout.orders] == [
        (("onion", "tomato"), 34), (("onion", "tomato", "tomato"), 47)]
    assert Kitchen(layout).reset().objects is not state.objects  # each reset its own dict


def _with_start(**changes) -> str:
    raw = ast.literal_eval(TUTORIAL_1.read_text())
    raw["start_state"].update(changes)
    return repr(raw)


def test_held_items_cooking_soups_and_timestep() -> None:
    text = _with_start(
        players=[{"position": [4, 3], "orientation": [0, 1], "held_object": {
            "name": "soup", "position": [4, 3], "_ingredients": [{"name": "onion"}],
            "_cooking_tick": 15, "cook_time": 15}},
            {"position": [1, 1], "orientation": [1, 0], "held_object": {"name": "dish"}}],
        objects=[{"name": "soup", "position": [2, 0], "_ingredients": [{"name": "tomato"}],
                  "_cooking_tick": 3, "cook_time": 7},
                 {"name": "onion", "position": [4, 2]}],
        timestep=10)
    layout = parse_overcooked(text, "t.layout")
    state = Kitchen(layout).reset()
    assert state.timestep == 10 and layout.starts == ((4, 3), (1, 1))
    assert state.chefs[0].held == Soup(("onion",), 15, 15) and state.chefs[1].held == "dish"
    assert state.objects == {(2, 0): Soup(("tomato",), 3, 7), (4, 2): "onion"}


@pytest.mark.parametrize(("changes", "problem"), [
    ({"objects": [{"name": "onion", "position": [2, 2]}]}, "a onion in the pot at (2, 2)"),
    ({"objects": [{"name": "dish", "position": [1, 1]}]}, "which is not a counter or pot"),
    ({"objects": [{"name": "plate", "position": [0, 0]}]}, "is a 'plate'"),
    ({"players": [{"position": [0, 0], "orientation": [0, 1]},
                  {"position": [1, 1], "orientation": [0, 1]}]}, "which is not floor"),
    ({"players": [{"position": [1, 1], "orientation": [1, 1]},
                  {"position": [2, 1], "orientation": [0, 1]}]}, "faces [1, 1]"),
    ({"objects": [{"name": "soup", "position": [2, 2], "_ingredients": [],
                   "_cooking_tick": -1}]}, "has 0 ingredients"),
    ({"objects": [{"name": "soup", "position": [2, 2], "_ingredients": [{"name": "onion"}],
                   "_cooking_tick": 9, "cook_time": 5}]}, "cooked 9 of 5 ticks"),
    ({"timestep": -1}, "timestep is -1"),
])
def test_bad_start_states_are_refused(changes: dict, problem: str) -> None:
    with pytest.raises(LayoutError, match="start_state: .*" + re.escape(problem)) as err:
        parse_overcooked(_with_start(**changes), "bad.layout")
    assert "\n" not in str(err.value) and str(err.value).startswith("bad.layout:")
