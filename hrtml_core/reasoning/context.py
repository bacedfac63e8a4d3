"""Building the structured context of a request from the live situation."""

from __future__ import annotations

from hrtml_core.kitchen.actions import ACTION_OF
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.render import describe_item, describe_soup, render_state
from hrtml_core.kitchen.state import Soup
from hrtml_core.reasoning.requests import ChefView, Context, KitchenView, RequestKind, Situation


def kitchen_view(situation: Situation) -> KitchenView:
    layout, state = situation.layout, situation.state
    lines, contents = [], []
    for p in layout.positions:
        item = state.objects.get(p.cell)
        if p.is_counter and item is None:
            continue  # empty counters are listed once, below
        what = ""
        if isinstance(item, Soup):
            what = f", a soup of {describe_soup(item)}"
        elif item is not None:
            what = f", holding {describe_item(item)}"
        elif p.is_pot:
            what = ", empty"
        lines.append(f"{p.id}: {p.kind} at {p.cell}{what}")
        if what and what != ", empty":
            contents.append(f"{p.kind} {p.id}: {what[2:].removeprefix('holding ')}")
    empty = [str(p.id) for p in layout.counters if p.cell not in state.objects]
    if empty:
        lines.append("empty counters: " + ", ".join(empty))
    chefs = []
    for role in ("robot", "human"):
        chef = state.chefs[situation.chef_index(role)]
        chefs.append(ChefView(role=role, cell=chef.cell, facing=ACTION_OF[chef.facing],
                              holding=describe_item(chef.held),
                              subtask=situation.assigned.get(role)))
    order = situation.order
    recipe = f"{order.describe()} ({order.value} points)" if order else "no order"
    return KitchenView(
        layout=layout.name,
        tick=state.timestep,
        ticks_left=max(0, (situation.ticks_total or layout.trial.ticks) - state.timestep),
        recipe=recipe,
        positions=lines,
        chefs=chefs,
        picture=render_state(layout, state),
        places=places(layout),
        contents=contents,
    )


def places(layout: Layout) -> list[str]:
    """The kitchen's fixed places by kind with their position ids, one line per kind."""
    kinds: dict[str, list[str]] = {}
    for p in layout.positions:
        kinds.setdefault(p.kind, []).append(str(p.id))
    return [f"{kind}: {', '.join(ids)}" for kind, ids in kinds.items()]


def build_context(kind: RequestKind, situation: Situation) -> Context:
    """The pydantic context of a request: what prompts are rendered from and what is logged."""
    graph = situation.graph
    return Context(
        kitchen=kitchen_view(situation),
        graph=graph.to_text() if graph is not None else "",
        message=situation.message,
        history=list(situation.history[-8:]),
        query_type=situation.query_type,
        free=list(situation.free),
        events=[f"tick {e.tick}: chef {e.chef} {e.kind.value} {e.item or ''} at {e.position}"
                for e in situation.events],
        extra={"kind": kind.value},
    )
