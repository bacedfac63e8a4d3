"""HRT-ML's edge costs and priorities: how far, in actions, the work ahead of a subtask is.

The cost table comes from the planner (`hrtml_core.planning.costs.cost_table`);
the graph only knows it answers `between(position, position)`.
"""

from __future__ import annotations

from typing import Any

import networkx as nx

from hrtml_core.graph.subtask import Subtask

UNREACHABLE_COST = 50
"""Edge cost used when no path joins two subtasks' positions (keeps priorities finite)."""


def edge_cost(parent: Subtask, child: Subtask, table: Any) -> int:
    """Cheapest action cost from doing `parent` to doing `child` (HRT-ML's edge cost)."""
    best: int | None = None
    for s in parent.targets:
        for t in child.targets:
            v = table.between(s, t)
            if v is not None and (best is None or v < best):
                best = v
    return UNREACHABLE_COST if best is None else best


def compute_priorities(nodes: dict[int, Subtask], g: nx.DiGraph, table: Any) -> None:
    """Set each node's priority: the largest accumulated edge cost from it to a sink."""
    for node_id in reversed(list(nx.topological_sort(g))):
        kids = list(g.successors(node_id))
        nodes[node_id].priority = float(max(
            (edge_cost(nodes[node_id], nodes[k], table) + nodes[k].priority for k in kids),
            default=0,
        ))
