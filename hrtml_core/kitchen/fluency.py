"""Teaming fluency: HRT-ML's measure of how hard a kitchen is to share.

HRT-ML (after Hoffman's fluency metrics) rates a layout by the share of its
free area that is *unobstructed*. A cell is *critical* (obstructed) when a
chef standing on it would cut the rest of the free space in two, so that the
other chef could no longer reach part of the kitchen: in graph terms, an
articulation point of the grid graph whose nodes are the free cells and whose
edges join 4-neighbours. Open rooms have few such cells; corridors and dead
ends are made of them. Fluency is the fraction of free cells that are not
critical: 1.0 for an open room, near 0 for a single long corridor.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from typing import Protocol

import networkx as nx

from hrtml_core.kitchen.layout import Cell

__all__ = ["critical_cells", "fluency", "free_cell_graph"]


class HasFreeCells(Protocol):
    """Anything with the free cells of a kitchen (a `Layout`, or a test stub)."""

    @property
    def free_cells(self) -> Iterable[Cell]: ...


def free_cell_graph(layout: HasFreeCells) -> nx.Graph:
    """The free cells as nodes, with an edge between every two 4-neighbours.

    Chefs move one cell up, down, left or right, so this is the graph of where
    they can walk; diagonal neighbours are not joined.
    """
    cells = set(layout.free_cells)
    graph = nx.Graph()
    graph.add_nodes_from(cells)
    for x, y in cells:
        for other in ((x + 1, y), (x, y + 1)):
            if other in cells:
                graph.add_edge((x, y), other)
    return graph


def critical_cells(layout: HasFreeCells) -> tuple[Cell, ...]:
    """The free cells that cut the free space in two when a chef stands there.

    These are the articulation points of `free_cell_graph`, sorted row-major
    (by y, then x) so that the result is stable. Kept per set of free cells
    (every agent of a trial asks, and a big kitchen takes a second).
    """
    return _critical(frozenset(layout.free_cells))


@lru_cache(maxsize=64)
def _critical(cells: frozenset[Cell]) -> tuple[Cell, ...]:
    points = nx.articulation_points(free_cell_graph(_Cells(cells)))
    return tuple(sorted(points, key=lambda cell: (cell[1], cell[0])))


class _Cells:
    def __init__(self, cells: frozenset[Cell]) -> None:
        self.free_cells = cells


def fluency(layout: HasFreeCells) -> float:
    """The share (0..1) of free cells that are not critical.

    A kitchen without free cells has no free area to share, so its fluency
    is undefined: that raises ValueError rather than returning a made-up 0 or 1.
    """
    free = set(layout.free_cells)
    if not free:
        raise ValueError("fluency is undefined for a layout without free cells")
    return (len(free) - len(critical_cells(layout))) / len(free)
