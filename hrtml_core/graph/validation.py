"""Whether a list of subtasks makes a usable graph, and the error when it does not.

Kept apart from the container so that answers can be checked without building
a graph, and so that every refusal (build, extend, revise) gives its reasons
in the same words.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable

import networkx as nx

from hrtml_core.errors import HrtmlError
from hrtml_core.graph.subtask import Status, Subtask, TaskType
from hrtml_core.kitchen.layout import Layout, Order, Tile

_X, _P = Tile.COUNTER, Tile.POT
_ALLOWED_TILES: dict[tuple[TaskType, str | None], frozenset[Tile]] = {
    (TaskType.GETTING, "onion"): frozenset({Tile.ONION, _X}),
    (TaskType.GETTING, "tomato"): frozenset({Tile.TOMATO, _X}),
    (TaskType.GETTING, "dish"): frozenset({Tile.DISH, _X}),
    (TaskType.GETTING, "soup"): frozenset({_P, _X}),
    (TaskType.PUTTING, "onion"): frozenset({_P, _X}),
    (TaskType.PUTTING, "tomato"): frozenset({_P, _X}),
    (TaskType.PUTTING, "dish"): frozenset({_X}),
    (TaskType.PUTTING, "soup"): frozenset({Tile.SERVING, _X}),
    (TaskType.OPERATING, None): frozenset({_P}),
}


class GraphError(HrtmlError):
    """A graph or revision that is refused; `reasons` says why."""

    def __init__(self, reasons: list[str]) -> None:
        self.reasons = reasons
        super().__init__("; ".join(reasons))


def allowed_tiles(task_type: TaskType, item: str | None) -> frozenset[Tile]:
    """Tiles a subtask of this type and item may target (Tiles equal their letters)."""
    return _ALLOWED_TILES.get((task_type, item), frozenset())


def validate(subtasks: list[Subtask], layout: Layout, order: Order | None) -> list[str]:
    """Every reason the subtasks do not make a usable graph (empty when fine)."""
    reasons: list[str] = []
    ids = [s.id for s in subtasks]
    dupes = sorted(i for i, n in Counter(ids).items() if n > 1)
    if dupes:
        reasons.append(f"duplicate subtask ids {dupes}")
    known = set(ids)
    n_pos = len(layout.positions)
    for s in subtasks:
        missing = [p for p in s.parents if p not in known]
        if missing:
            reasons.append(f"subtask {s.id} has unknown parents {missing}")
        if s.id in s.parents:
            reasons.append(f"subtask {s.id} is its own parent")
        if s.task_type == TaskType.MOVING:
            if s.destination is None or not layout.is_free(tuple(s.destination)):
                reasons.append(f"subtask {s.id} moves to {s.destination}, which is not a "
                               "floor cell")
            continue
        if s.task_type in (TaskType.GETTING, TaskType.PUTTING) and s.item is None:
            reasons.append(f"subtask {s.id} ({s.task_type.value}) names no item")
            continue
        if s.task_type == TaskType.OPERATING and s.item is not None:
            reasons.append(f"subtask {s.id} operates a pot but names an item ({s.item})")
            continue
        if not s.targets:
            reasons.append(f"subtask {s.id} has no target positions")
        allowed = allowed_tiles(s.task_type, s.item)
        for t in s.targets:
            if not 0 <= t < n_pos:
                reasons.append(f"subtask {s.id} targets unknown position {t} "
                               f"(ids run from 0 to {n_pos - 1})")
            elif layout.positions[t].tile not in allowed:
                kinds = " or ".join(sorted(tile.kind for tile in allowed))
                reasons.append(f"subtask {s.id} ({s.name}) targets position {t}, a "
                               f"{layout.positions[t].kind}; expected a {kinds}")
    if reasons:
        return reasons
    g = build_digraph(subtasks)
    if not nx.is_directed_acyclic_graph(g):
        cycle = nx.find_cycle(g)
        reasons.append("the graph has a cycle: " + " -> ".join(str(a) for a, _ in cycle))
        return reasons
    if order is not None:
        problem = _coverage_problem(subtasks, g, layout, order)
        if problem:
            reasons.append(problem)
    return reasons



def build_digraph(subtasks: Iterable[Subtask]) -> nx.DiGraph:
    """The parent -> child DiGraph of the subtasks (no checks)."""
    g = nx.DiGraph()
    for s in subtasks:
        g.add_node(s.id)
    for s in subtasks:
        for p in s.parents:
            g.add_edge(p, s.id)
    return g


def _targets_tile(s: Subtask, layout: Layout, tile: Tile) -> bool:
    return any(layout.positions[t].tile == tile for t in s.targets)


def _fetched(put: Subtask, g: nx.DiGraph, by_id: dict[int, Subtask]) -> bool:
    """Whether something before `put` gets the item it puts (or it is done already):
    a put whose fetch was removed waits for ever for a chef who holds the item."""
    return put.status == Status.SUCCESS or any(
        by_id[i].task_type == TaskType.GETTING and by_id[i].item == put.item
        for i in nx.ancestors(g, put.id))


def _coverage_problem(subtasks: list[Subtask], g: nx.DiGraph, layout: Layout,
                      order: Order) -> str | None:
    """Why the graph does not make and serve the order's soup, or None."""
    by_id = {s.id: s for s in subtasks}
    need = Counter(order.ingredients)
    serves = [s for s in subtasks if s.task_type == TaskType.PUTTING and s.item == "soup"
              and _targets_tile(s, layout, Tile.SERVING)]
    if not serves:
        return "no subtask serves the soup (PUTTING soup on a serving window)"
    for serve in serves:
        above = nx.ancestors(g, serve.id)
        plates = [by_id[i] for i in above if by_id[i].task_type == TaskType.GETTING
                  and by_id[i].item == "soup" and _targets_tile(by_id[i], layout, Tile.POT)]
        for plate in plates:
            before_plate = nx.ancestors(g, plate.id)
            has_dish = any(by_id[i].task_type == TaskType.GETTING and by_id[i].item == "dish"
                           for i in before_plate)
            cooks = [by_id[i] for i in before_plate if by_id[i].task_type == TaskType.OPERATING]
            for cook in cooks:
                puts = Counter(by_id[i].item for i in nx.ancestors(g, cook.id)
                               if by_id[i].task_type == TaskType.PUTTING
                               and by_id[i].item in need
                               and _targets_tile(by_id[i], layout, Tile.POT)
                               and _fetched(by_id[i], g, by_id))
                if has_dish and all(puts[k] >= n for k, n in need.items()):
                    return None
    return (f"the graph does not cover the recipe ({order.describe()}) through to serving: "
            "serving needs a soup plated from a pot with a dish, after cooking started on "
            "a pot that got every ingredient")
