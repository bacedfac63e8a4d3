"""Layout files: both formats load, and every kind of mistake gets a clear, located error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen import builtin_layout_names, load_layout
from hrtml_core.kitchen.layout_overcooked import parse_overcooked
from hrtml_core.kitchen.layout_toml import parse_native

GOOD = '''name = "tiny"
grid = """
XXPXX
O1 2X
XDXSX
"""

[rules]
soup_value = 53
partial_credit = true

[[orders]]
ingredients = ["onion", "onion", "onion"]
'''


def _error(text: str, parse=parse_native) -> LayoutError:
    with pytest.raises(LayoutError) as info:
        parse(text, "k.toml")
    return info.value


def test_native_layout_loads_with_settings():
    lay = parse_native(GOOD, "tiny.toml")
    assert lay.name == "tiny"
    assert (lay.width, lay.height) == (5, 3)
    assert lay.starts == ((1, 1), (3, 1))
    assert lay.orders[0].value == 53
    assert lay.rules.partial_credit
    assert lay.robot == 0 and lay.human == 1


def test_position_ids_are_row_major_and_stable():
    lay = parse_native(GOOD, "tiny.toml")
    ids = [(p.id, p.cell, p.tile.value) for p in lay.positions]
    assert ids[:5] == [(0, (0, 0), "X"), (1, (1, 0), "X"), (2, (2, 0), "P"), (3, (3, 0), "X"),
                       (4, (4, 0), "X")]
    assert ids[5] == (5, (0, 1), "O")
    assert lay.position(2).kind == "pot"
    assert parse_native(GOOD, "again.toml").positions == lay.positions
    with pytest.raises(KeyError, match="ids run from 0 to"):
        lay.position(99)


def test_ragged_grid_names_line_and_width():
    err = _error(GOOD.replace("O1 2X", "O1 2XX"))
    assert err.line == 4
    assert "ragged grid" in str(err) and "row 1 is 6 cells wide" in str(err)
    assert "every row the same width" in str(err)


def test_open_border():
    err = _error(GOOD.replace("XDXSX", "XD SX"))
    assert err.line == 5 and "open border" in str(err) and "(2, 2)" in str(err)


def test_unknown_character():
    err = _error(GOOD.replace("O1 2X", "O1Q2X"))
    assert err.line == 4 and "unknown character 'Q' at (2, 1)" in str(err)


@pytest.mark.parametrize("old,new,missing", [
    ("XXPXX", "XXXXX", "pot"),
    ("XDXSX", "XXXSX", "dish dispenser"),
    ("XDXSX", "XDXXX", "serving window"),
])
def test_missing_station(old, new, missing):
    assert f"no {missing}" in str(_error(GOOD.replace(old, new)))


def test_order_needs_a_dispenser_and_known_ingredients():
    err = _error(GOOD.replace('["onion", "onion", "onion"]', '["onion", "tomato"]'))
    assert "needs tomato but the grid has no tomato dispenser" in str(err)
    assert err.line == 12
    err = _error(GOOD.replace('["onion", "onion", "onion"]', '["onion", "carrot"]'))
    assert "unknown ingredient 'carrot'" in str(err)
    err = _error(GOOD.replace('["onion", "onion", "onion"]', '["onion"] * 4'))
    assert "not valid TOML" in str(err) and err.line == 13


def test_bad_setting_names_key_line():
    err = _error(GOOD.replace("soup_value = 53", "soup_value = -1"))
    assert err.line == 9 and "rules.soup_value" in str(err)
    err = _error(GOOD.replace("soup_value = 53", "soup_vaule = 53"))
    assert err.line == 9 and "soup_vaule" in str(err)


def test_two_chefs_exactly():
    assert "start '2' appears 0 times" in str(_error(GOOD.replace("O1 2X", "O1  X")))
    assert "two chefs" in str(_error(GOOD.replace("O1 2X", "O132X")))


def test_overcooked_layout_reads_as_is():
    text = (Path(__file__).parent / "data" / "cramped_room.layout").read_text()
    lay = parse_overcooked(text, "cramped_room.layout")
    assert lay.terrain[0] == "XXPXX" and lay.starts == ((1, 2), (3, 1))
    assert [o.value for o in lay.orders] == [20]
    assert lay.trial.ticks == 400


def test_overcooked_layout_is_not_evaluated(tmp_path):
    evil = '{"grid": __import__("os").system("echo pwned")}'
    err = _error(evil, parse_overcooked)
    assert "not a plain dict literal" in str(err)
    err = _error('{"grid": "XXX\n', parse_overcooked)
    assert "not a Python dict literal" in str(err) and err.line == 1


def test_overcooked_unknown_key():
    err = _error('{\n "grid": """XPX\nO1X""",\n "horizon": 3}', parse_overcooked)
    assert "unknown key 'horizon'" in str(err) and err.line == 4


def test_every_builtin_layout_loads():
    names = builtin_layout_names()
    for expected in ("tutorial", "easy", "medium", "hard", "cramped_room",
                     "asymmetric_advantages", "coordination_ring", "forced_coordination",
                     "counter_circuit"):
        assert expected in names
    for name in names:
        lay = load_layout(name)
        assert lay.name == name and lay.orders


def test_cli_bad_layout_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(GOOD.replace("O1 2X", "O1 2XX"))
    proc = subprocess.run([sys.executable, "-m", "hrtml_core.cli", "layouts", "show", str(bad)],
                          capture_output=True, text=True, check=False)  # exit 2 expected
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and f"{bad}:4: ragged grid" in lines[0]


def test_cli_unknown_layout_lists_builtins():
    proc = subprocess.run([sys.executable, "-m", "hrtml_core.cli", "layouts", "show", "nope"],
                          capture_output=True, text=True, check=False)  # exit 2 expected
    assert proc.returncode == 2 and "no such layout" in proc.stderr and "easy" in proc.stderr
