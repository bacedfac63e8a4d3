"""Kitchen rules beyond the golden replays: events, HRT-ML's scoring settings, rendering."""

from __future__ import annotations

import pytest

from hrtml_core.kitchen import ActionError, EventKind, Kitchen, Soup, load_layout
from hrtml_core.kitchen.layout_toml import parse_native
from hrtml_core.kitchen.render import render_layout, render_state
from hrtml_core.kitchen.scoring import partial_credit

# Chef 0 at (1, 1) faces the onion dispenser to its left and the pot above it.
TEXT = '''grid = """
XPXXX
O1 2S
XXDTX
"""
[rules]
{rules}
[[orders]]
ingredients = ["onion", "onion", "onion"]
value = 53
[[orders]]
ingredients = ["tomato"]
value = 10
'''


def kitchen(rules: str = "") -> Kitchen:
    return Kitchen(parse_native(TEXT.format(rules=rules), "k.toml"))


def run(k: Kitchen, actions, state=None):
    state = state or k.reset()
    events, reward = [], 0
    for ja in actions:
        r = k.step(state, ja)
        state, reward = r.state, reward + r.reward
        events.extend(r.events)
    return state, reward, events


def cook_onion_soup(k: Kitchen, n: int = 3):
    """Chef 0 fetches n onions, starts the pot and waits for the soup."""
    acts = []
    for _ in range(n):
        acts += [("left", "stay"), ("interact", "stay"), ("up", "stay"), ("interact", "stay")]
    acts += [("interact", "stay")]
    return run(k, acts)


def test_events_carry_chef_and_position_ids():
    k = kitchen()
    state, _, events = cook_onion_soup(k)
    pot = k.layout.position_at[(1, 0)].id
    onion = k.layout.position_at[(0, 1)].id
    kinds = [(e.kind, e.chef, e.position) for e in events]
    assert kinds[:2] == [(EventKind.PICKED, 0, onion), (EventKind.ADDED_TO_POT, 0, pot)]
    started = [e for e in events if e.kind == EventKind.STARTED_COOKING]
    assert started and started[0].ingredients == ("onion",) * 3
    soup = state.objects[(1, 0)]
    assert isinstance(soup, Soup) and soup.is_cooking and soup.cook_time == 20


def test_pot_takes_at_most_capacity_then_soup_ready():
    k = kitchen()
    state, _, _ = cook_onion_soup(k, n=3)
    # The pot is cooking: a fourth onion is refused and the chef keeps it.
    state, _, events = run(k, [("left", "stay"), ("interact", "stay"), ("up", "stay"),
                               ("interact", "stay")], state)
    assert state.chefs[0].held == "onion"
    assert not any(e.kind == EventKind.ADDED_TO_POT for e in events)
    state, _, events = run(k, [("stay", "stay")] * 20, state)
    ready = [e for e in events if e.kind == EventKind.SOUP_READY]
    assert len(ready) == 1 and ready[0].chef is None
    assert state.objects[(1, 0)].is_ready


def test_dish_plates_a_ready_soup_and_chefs_block_each_other():
    k = kitchen()
    start = k.reset()
    c0, c1 = start.chefs
    state = start._replace(chefs=(c0._replace(held="dish"), c1),
                           objects={(1, 0): Soup(("onion",) * 3, 20, 20)})
    state, _, events = run(k, [("interact", "stay")], state)
    assert [(e.kind, e.chef) for e in events] == [(EventKind.PLATED, 0)]
    assert isinstance(state.chefs[0].held, Soup) and (1, 0) not in state.objects
    # Chef 0 steps right to (2, 1); chef 1 stands on (3, 1): moving into it is blocked.
    state, _, events = run(k, [("right", "stay"), ("right", "stay")], state)
    assert state.chefs[0].cell == (2, 1)
    assert [(e.kind, e.chef) for e in events] == [(EventKind.BLOCKED, 0)]
    # Moving into each other (a swap) blocks both; the new facings still apply.
    state, _, events = run(k, [("right", "left")], state)
    assert [c.cell for c in state.chefs] == [(2, 1), (3, 1)]
    assert [c.facing for c in state.chefs] == [(1, 0), (-1, 0)]
    assert {e.chef for e in events if e.kind == EventKind.BLOCKED} == {0, 1}
    # Chef 1 turns to the serving window (not floor): it stays, so chef 0 is blocked again.
    state, _, events = run(k, [("right", "right")], state)
    assert [c.cell for c in state.chefs] == [(2, 1), (3, 1)]
    assert [(e.kind, e.chef) for e in events] == [(EventKind.BLOCKED, 0)]


def deliver(k: Kitchen, ingredients: tuple[str, ...], served: int = 0):
    """Put a ready soup in chef 1's hands next to the serving window and deliver it."""
    state = k.reset()
    soup = Soup(ingredients, 20, 20)
    c0, c1 = state.chefs
    state = state._replace(chefs=(c0, c1._replace(held=soup, facing=(1, 0))), served=served)
    r = k.step(state, ("stay", "interact"))
    return r


def test_menu_mode_scores_listed_recipes_only():
    k = kitchen()
    assert deliver(k, ("onion",) * 3).reward == 53
    assert deliver(k, ("tomato",)).reward == 10
    assert deliver(k, ("onion", "onion")).reward == 0
    r = deliver(k, ("onion",) * 3)
    assert r.events[0].kind == EventKind.DELIVERED and r.events[0].points == 53
    assert r.state.served == 1 and r.state.chefs[1].held is None


def test_partial_credit_formula():
    k = kitchen("partial_credit = true")
    assert deliver(k, ("onion", "onion")).reward == 35          # 53 * 2/3
    assert deliver(k, ("onion", "onion", "tomato")).reward == 17  # 53 * (2 - 1)/3
    assert deliver(k, ("tomato", "tomato")).reward == 0          # tomato order: 10*(1-1)/1
    assert deliver(k, ("onion",) * 3).reward == 53


def test_queue_mode_scores_only_the_current_order():
    k = kitchen('order_mode = "queue"')
    assert deliver(k, ("onion",) * 3, served=0).reward == 53
    assert deliver(k, ("tomato",), served=0).reward == 0
    assert deliver(k, ("tomato",), served=1).reward == 10
    assert deliver(k, ("onion",) * 3, served=2).reward == 53  # the queue cycles


def test_bonus_orders_multiply():
    k = Kitchen(parse_native(TEXT.format(rules="order_bonus = 3").replace(
        "value = 10", "value = 10\nbonus = true"), "k.toml"))
    assert deliver(k, ("tomato",)).reward == 30


def test_partial_credit_never_negative():
    from hrtml_core.kitchen.layout import Order
    order = Order(ingredients=("onion",) * 3, value=53)
    assert partial_credit(order, ("tomato",) * 3) == 0


def test_step_is_pure_and_rejects_bad_actions():
    k = kitchen()
    start = k.reset()
    r = k.step(start, ("left", "interact"))
    assert start.chefs[0].facing == (0, -1) and start.objects == {}
    assert r.state.chefs[0].facing == (-1, 0)
    with pytest.raises(ActionError, match="one of up, down"):
        k.step(start, ("jump", "stay"))


def test_render_state_and_layout():
    k = kitchen()
    state, _, _ = cook_onion_soup(k)
    text = render_state(k.layout, state)
    assert "P3~" in text and "chef 0 (robot)" in text and "cooking 1/20" in text
    lay = load_layout("hard")
    from hrtml_core.kitchen.fluency import critical_cells
    pic = render_layout(lay, critical_cells(lay))
    assert "x" in pic and "P" in pic and "start 1: robot" in pic
