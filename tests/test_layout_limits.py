"""Layout files that are wrong-typed, out of bounds, too big or unsolvable: one located line.

Issue 14's reproductions (the values it lists), plus property tests: any value of any
type under any key gives a Layout or a LayoutError, never another exception.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrtml_core.cli import main
from hrtml_core.errors import LayoutError
from hrtml_core.kitchen import load_layout
from hrtml_core.kitchen.layout import MAX_GRID_SIDE
from hrtml_core.kitchen.layout_overcooked import parse_overcooked
from hrtml_core.kitchen.layout_toml import parse_native

DATA = Path(__file__).parent / "data"
CRAMPED = (DATA / "cramped_room.layout").read_text()
EASY = (Path(__file__).parents[1] / "hrtml_core" / "layouts" / "easy.toml").read_text()


def _overcooked_with(extra: str) -> str:
    return CRAMPED.replace('"rew_shaping_params": None', f'"rew_shaping_params": None, {extra}')


def _one_line_error(parse, text: str, source: str) -> LayoutError:
    with pytest.raises(LayoutError) as info:
        parse(text, source)
    message = str(info.value)
    assert "\n" not in message and message.startswith(source)
    return info.value


@pytest.mark.parametrize("extra,key,expected", [
    ('"cook_time": "soon"', "cook_time", "an integer"),
    ('"cook_time": -5', "cook_time", "greater than or equal to 0"),
    ('"delivery_reward": "lots"', "delivery_reward", "an integer"),
    ('"delivery_reward": 1.5', "delivery_reward", "an integer"),
    ('"delivery_reward": -100', "delivery_reward", "greater than or equal to 0"),
    ('"onion_time": "a"', "onion_time", "an integer"),
    ('"recipe_values": [None]', "recipe_values.1", "an integer"),
    ('"recipe_values": 5', "recipe_values", "a valid list"),
    ('"recipe_values": "abc"', "recipe_values", "a valid list"),
    ('"onion_value": "a"', "onion_value", "an integer"),
    ('"num_items_for_soup": True', "num_items_for_soup", "an integer"),
    ('"recipe_times": [{"ingredients": ["beef"]}]', "recipe_times.1", "an integer"),
    ('"order_bonus": 1000', "order_bonus", "less than or equal to 100"),
    ('"cook_time": 10**30', None, "plain dict literal"),
])
def test_wrong_typed_overcooked_values_name_the_key(extra, key, expected):
    err = _one_line_error(parse_overcooked, _overcooked_with(extra), "k.layout")
    if key is None:
        assert expected in str(err)
        return
    assert err.line == 10  # the line the key is on
    assert err.problem.startswith(f"{key} is ") and expected in (err.expected or "")


def test_unknown_ingredient_in_overcooked_orders_names_it():
    err = _one_line_error(parse_overcooked, CRAMPED.replace('"onion", "onion", "onion"',
                                                            '"onion", "beef"'), "k.layout")
    assert err.line == 7 and "start_all_orders.1.ingredients.2 is 'beef'" in str(err)


@pytest.mark.parametrize("old,new,key,expected", [
    ("seconds = 60", "seconds = 1e308", "trial.seconds", "less than or equal to 3600"),
    ("seconds = 60", "seconds = inf", "trial.seconds", "finite"),
    ("seconds = 60", "seconds = nan", "trial.seconds", "finite"),
    ("tick_seconds = 0.25", "tick_seconds = 1e-300", "trial.tick_seconds", "0.01"),
    ("seconds = 60", "seconds = 0.001", "[trial]", "no tick"),
    ("cook_time = 20", 'cook_time = "soon"', "rules.cook_time", "an integer"),
    ("soup_value = 53", "soup_value = 1e400", "rules.soup_value", "finite"),
])
def test_out_of_bounds_toml_values_name_the_key(old, new, key, expected):
    err = _one_line_error(parse_native, EASY.replace(old, new), "k.toml")
    assert err.problem.startswith(key) and expected in str(err)
    assert err.line is not None


@pytest.mark.parametrize("text", [
    "a = " + "[" * 5000 + "]" * 5000,
    "a = " + "{b = " * 3000 + "1" + "}" * 3000,
])
def test_deeply_nested_toml_is_one_error(text):
    err = _one_line_error(parse_native, text, "deep.toml")
    assert "nested too deeply" in str(err)


def test_deeply_nested_layout_is_one_error():
    _one_line_error(parse_overcooked, "[" * 100_000 + "]" * 100_000, "deep.layout")
    _one_line_error(parse_overcooked, '{"grid": ' + "(" * 150 + "1" + ")" * 150 + "}",
                    "deep.layout")


def _grid_toml(grid: str, extra: str = "") -> str:
    return f'{extra}\ngrid = """\n{grid}\n"""\n[[orders]]\ningredients = ["onion"]\n'


@pytest.mark.parametrize("grid,reason", [
    ("XPXXX\nXXXXX\nO1 2X\nXDXSX", "no chef can reach a pot"),
    ("XXPXX\nX1 2D\nXXXSX\nXOXXX", "no chef can reach an onion dispenser"),
    ("XXPXX\nO1 2X\nXXXXX\nXDXSX", "no chef can reach a dish dispenser"),
    ("XXPXXX\nO1XX2S\nXDXXXX", "the chefs share no counter"),
    ("XXPXXX\nO1 XXX\nXDXX2X\nXXXSXX", "chef 2 at (4, 2) is walled off"),
])
def test_unsolvable_kitchens_are_refused_with_the_reason(grid, reason):
    err = _one_line_error(parse_native, _grid_toml(grid), "k.toml")
    assert "unsolvable kitchen" in str(err) and reason in str(err)
    assert "allow_unsolvable = true" in str(err)
    # ... unless the file (or the caller) says so.
    assert parse_native(_grid_toml(grid, "allow_unsolvable = true"), "k.toml")
    assert parse_native(_grid_toml(grid), "k.toml", allow_unsolvable=True)


def test_forced_coordination_is_solvable_through_its_counters():
    load_layout("forced_coordination")  # split in two, joined by the dividing counters
    # The same split without a counter both halves touch cannot serve anything.
    text = _grid_toml("XXXPX\nOXX1P\nO2XXX\nDXXXX\nXXXSX")
    with pytest.raises(LayoutError, match="share no counter"):
        parse_native(text, "k.toml")


def test_unsolvable_overcooked_layout_is_refused():
    walled = CRAMPED.replace("XXPXX", "XXXXX").replace("X1  X", "X1  P")
    assert parse_overcooked(walled, "ok.layout")  # the pot moved next to the floor: fine
    boxed = CRAMPED.replace("O  2O", "OXXXO").replace("X1  X", "X12 X")
    with pytest.raises(LayoutError, match="unsolvable kitchen"):
        parse_overcooked(boxed, "k.layout")
    assert parse_overcooked(boxed, "k.layout", allow_unsolvable=True)


def test_too_large_grids_and_files_are_refused(tmp_path):
    side = MAX_GRID_SIDE + 1
    rows = ["X" * side] + ["X" + " " * (side - 2) + "X"] * (side - 2) + ["X" * side]
    rows[1] = "P1 2" + rows[1][4:-4] + "ODSX"
    err = _one_line_error(parse_native, _grid_toml("\n".join(rows)), "big.toml")
    assert f"{side}x{side}" in str(err) and f"at most {MAX_GRID_SIDE}x{MAX_GRID_SIDE}" in str(err)
    huge = tmp_path / "huge.toml"
    huge.write_text("# padding\n" * 200_000)
    with pytest.raises(LayoutError, match="bytes"):
        load_layout(huge)


@pytest.mark.parametrize("command", [["layouts", "show"], ["chat", "-m", "hello", "--layout"]])
def test_commands_that_read_layouts_print_one_line(tmp_path, capsys, command):
    bad = tmp_path / "bad.layout"
    bad.write_text(_overcooked_with('"cook_time": "soon"'))
    with pytest.raises(SystemExit) as info:
        main([*command, str(bad)])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {bad}:10: cook_time is 'soon' (expected an integer)"


# -- properties ---------------------------------------------------------------------

_values = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-10**30, max_value=10**30)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner,
                                                               max_size=3),
    max_leaves=6)
_OVERCOOKED_KEYS = ["onion_value", "tomato_value", "onion_time", "tomato_time", "cook_time",
                    "delivery_reward", "recipe_values", "recipe_times", "num_items_for_soup",
                    "order_bonus", "layout_name", "start_all_orders", "start_bonus_orders",
                    "rew_shaping_params"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(_OVERCOOKED_KEYS), value=_values)
def test_any_value_under_any_overcooked_key_is_a_layout_or_one_error(key, value):
    text = CRAMPED.replace('"rew_shaping_params": None', f'"{key}": {value!r}')
    if "nan" in repr(value) or "inf" in repr(value):
        text = text.replace(repr(value), "float('nan')")  # not a literal: refused, not crashed
    try:
        parse_overcooked(text, "p.layout")
    except LayoutError as err:
        assert "\n" not in str(err)


_TOML_KEYS = [("trial", "seconds"), ("trial", "tick_seconds"), ("rules", "cook_time"),
              ("rules", "soup_value"), ("rules", "order_bonus"), ("rules", "pot_capacity"),
              ("rules", "ingredient_values"), ("rules", "ingredient_cook_times"),
              ("chefs", "robot"), ("rules", "order_mode")]
_toml_values = st.one_of(
    st.integers(min_value=-10**25, max_value=10**25).map(str),
    st.floats().map(lambda f: "nan" if math.isnan(f) else ("inf" if f == float("inf") else (
        "-inf" if f == float("-inf") else repr(f)))),
    st.text(alphabet="ab1 ", max_size=5).map(lambda s: f'"{s}"'),
    st.sampled_from(["true", "[]", "[1, 2]", "{ onion = -1 }", "{ onion = 1e9 }", '{ beef = 1 }']),
)


@settings(max_examples=150, deadline=None)
@given(where=st.sampled_from(_TOML_KEYS), value=_toml_values)
def test_any_value_under_any_toml_key_is_a_layout_or_one_error(where, value):
    table, key = where
    text = EASY.replace(f"[{table}]\n", f"[{table}]\n{key} = {value}\n", 1)
    lines = [ln for ln in text.splitlines()
             if not (ln.startswith(f"{key} =") and ln != f"{key} = {value}")]
    try:
        lay = parse_native("\n".join(lines), "p.toml")
    except LayoutError as err:
        assert "\n" not in str(err) and str(err).startswith("p.toml")
    else:
        assert 1 <= lay.trial.ticks <= 100_000
