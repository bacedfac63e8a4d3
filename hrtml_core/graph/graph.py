"""HRT-ML's subtask graph: a DAG of subtasks over a networkx DiGraph.

The graph holds the plan for one soup (one order). It is validated whenever
it is built or revised: a revision that would break it is refused with the
reasons and the graph stays as it was. Statuses change during a trial (the
Manager marks subtasks executing, done or failed); `refresh` derives which
subtasks are ready from their parents.

This module is the container and its queries; the checks live in
`validation`, edge costs and priorities in `priorities`, and what each
revision does in `apply_revisions`.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from typing import Any

from hrtml_core.graph import priorities
from hrtml_core.graph.apply_revisions import apply_revision
from hrtml_core.graph.revisions import Revision
from hrtml_core.graph.subtask import OPEN_STATUSES, Status, Subtask
from hrtml_core.graph.validation import GraphError, build_digraph, validate
from hrtml_core.kitchen.layout import Layout, Order

__all__ = ["GraphError", "SubtaskGraph"]
"""GraphError is re-exported for importers of `hrtml_core.graph.graph` that predate the split."""

_FINISHED = frozenset({Status.SUCCESS})
_KEEP = frozenset({Status.SUCCESS, Status.EXECUTING, Status.EMERGENCY})


class SubtaskGraph:
    """The subtask DAG for one order. Build it from subtasks; it validates them."""

    def __init__(self, subtasks: Iterable[Subtask], layout: Layout, order: Order | None,
                 soup: int = 0, costs: Any | None = None) -> None:
        items = [s.model_copy(deep=True) for s in subtasks]
        reasons = validate(items, layout, order)
        if reasons:
            raise GraphError(reasons)
        self.layout = layout
        self.order = order
        self.soup = soup
        """Which soup of the trial this graph is for (0 for the first)."""
        self.costs = costs
        """A planner cost table; when given, priorities are kept up to date."""
        self._set(items)

    def _set(self, items: list[Subtask]) -> None:
        self._nodes: dict[int, Subtask] = {s.id: s for s in sorted(items, key=lambda s: s.id)}
        self.g = build_digraph(self._nodes.values())
        if self.costs is not None:
            self.compute_priorities(self.costs)
        self.refresh()

    # ------------------------------------------------------------ reading --
    @property
    def subtasks(self) -> list[Subtask]:
        return list(self._nodes.values())

    def __len__(self) -> int:
        return len(self._nodes)

    def __contains__(self, subtask_id: object) -> bool:
        return subtask_id in self._nodes

    def get(self, subtask_id: int) -> Subtask:
        try:
            return self._nodes[subtask_id]
        except KeyError:
            raise GraphError([f"no subtask {subtask_id} (ids: {sorted(self._nodes)})"]) from None

    def children(self, subtask_id: int) -> list[int]:
        return sorted(self.g.successors(subtask_id))

    def next_id(self) -> int:
        return max(self._nodes, default=-1) + 1

    def ready(self) -> list[Subtask]:
        """Subtasks a chef may start now: emergencies first, then by priority (highest first)."""
        open_ = [s for s in self._nodes.values() if s.status in OPEN_STATUSES
                 and all(self._nodes[p].status in _FINISHED for p in s.parents)]
        return sorted(open_, key=lambda s: (s.status != Status.EMERGENCY, -s.priority, s.id))

    @property
    def done(self) -> bool:
        """Whether every non-temporary subtask succeeded (the soup was served)."""
        return all(s.status == Status.SUCCESS for s in self._nodes.values() if not s.temporary)

    def soup_nodes(self, soup: int) -> list[Subtask]:
        return [s for s in self._nodes.values() if s.soup == soup and not s.temporary]

    def extend(self, subtasks: list[Subtask], order: Order) -> None:
        """Add the next soup's subtasks (a lookahead), checked against its own order.

        The new subtasks may wait for current ones (e.g. the pot being emptied);
        the whole graph stays valid for the current order, or nothing changes.
        """
        new = [s.model_copy(deep=True) for s in subtasks]
        own = {s.id for s in new}
        alone = [s.model_copy(update={"parents": [p for p in s.parents if p in own]})
                 for s in new]
        reasons = validate(alone, self.layout, order)
        if set(own) & set(self._nodes):
            reasons.append("the new subtasks reuse ids of the graph")
        candidate = [s.model_copy(deep=True) for s in self._nodes.values()] + new
        reasons += validate(candidate, self.layout, self.order)
        if reasons:
            raise GraphError(reasons)
        self._set(candidate)

    def drop_soup(self, soup: int, next_order: Order | None) -> None:
        """The soup was served: forget its subtasks; the graph is now for the next order."""
        keep = []
        gone = {s.id for s in self._nodes.values() if s.soup == soup and not s.temporary}
        for s in self._nodes.values():
            if s.id in gone:
                continue
            node = s.model_copy(deep=True)
            node.parents = [p for p in node.parents if p not in gone]
            keep.append(node)
        reasons = validate(keep, self.layout, next_order) if keep else []
        if reasons:
            raise GraphError(reasons)
        self.order = next_order
        self.soup = soup + 1
        self._set(keep)

    # ------------------------------------------------------------- status --
    def refresh(self) -> list[tuple[int, Status, Status]]:
        """Derive READY / NOT_READY from the parents; returns the changes."""
        changes = []
        for s in self._nodes.values():
            if s.status in _KEEP:
                continue
            ready = all(self._nodes[p].status in _FINISHED for p in s.parents)
            new = Status.READY_TO_EXECUTE if ready else Status.NOT_READY
            if new != s.status:
                changes.append((s.id, s.status, new))
                s.status = new
        return changes

    def update(self, subtask_id: int, **fields: Any) -> Subtask:
        """Change attributes of one subtask in place (status, assignee, running time...)."""
        node = self.get(subtask_id)
        for key, value in fields.items():
            if key not in Subtask.model_fields or key in ("id", "parents"):
                raise GraphError([f"cannot update {key!r} of a subtask"])
            setattr(node, key, value)
        return node

    def mark(self, subtask_id: int, status: Status) -> list[tuple[int, Status, Status]]:
        """Set a status and refresh the others; returns every change."""
        node = self.get(subtask_id)
        old = node.status
        node.status = status
        if status in (Status.SUCCESS, Status.FAILURE, Status.READY_TO_EXECUTE):
            node.assignee = None
        changes = [(subtask_id, old, status)] if old != status else []
        return changes + self.refresh()

    # ------------------------------------------------------------ revising --
    def apply(self, revisions: Revision | list[Revision]) -> list[str]:
        """Apply revisions together, or none of them: GraphError with the reasons.

        Returns a readable line per change, for logs and the chat reply.
        """
        revs = revisions if isinstance(revisions, list) else [revisions]
        items = {s.id: s.model_copy(deep=True) for s in self._nodes.values()}
        notes: list[str] = []
        for rev in revs:
            notes.extend(apply_revision(items, rev, self.layout))
        candidate = list(items.values())
        reasons = validate(candidate, self.layout, self.order)
        if reasons:
            raise GraphError(reasons)
        self._set(candidate)
        return notes

    def copy(self) -> SubtaskGraph:
        """An independent copy of the nodes and edges; the layout, order and cost table
        (immutable, and large) are shared, not copied."""
        shared = {id(self.layout): self.layout, id(self.costs): self.costs,
                  id(self.order): self.order}
        return copy.deepcopy(self, memo=shared)

    # -------------------------------------------------------------- costs --
    def edge_cost(self, parent: int, child: int, table: Any) -> int:
        """Cheapest action cost from doing `parent` to doing `child` (HRT-ML's edge cost).

        `table` is a planner cost table (`hrtml_core.planning.costs.cost_table`).
        """
        return priorities.edge_cost(self._nodes[parent], self._nodes[child], table)

    def compute_priorities(self, table: Any) -> None:
        """Priority = largest accumulated edge cost from the node to a sink."""
        priorities.compute_priorities(self._nodes, self.g, table)

    # ---------------------------------------------------------- rendering --
    def to_text(self, table: Any | None = None) -> str:
        """The graph for prompts and logs: one line per subtask, then the edges."""
        table = table if table is not None else self.costs
        head = f"Subtask graph for {self.order.describe()}" if self.order else "Subtask graph"
        lines = [head + ":"]
        for s in self._nodes.values():
            parents = ",".join(map(str, s.parents)) or "-"
            pref = f"; prefers {s.preferred}" if s.preferred else ""
            who = f"; assigned to {s.assignee}" if s.assignee else ""
            lines.append(f"  {s.short()}; parents {parents}; priority {s.priority:g}{pref}{who}")
        if table is not None and self.g.number_of_edges():
            costs = ", ".join(f"{p}->{c} ({self.edge_cost(p, c, table)})"
                              for p, c in sorted(self.g.edges))
            lines.append(f"  edges (cost): {costs}")
        return "\n".join(lines)

    def to_json(self, table: Any | None = None) -> dict[str, Any]:
        """The graph for the UI and the store: nodes and edges with costs."""
        table = table if table is not None else self.costs
        return {
            "order": self.order.describe() if self.order else None,
            "soup": self.soup,
            "nodes": [s.model_dump(mode="json") for s in self._nodes.values()],
            "edges": [
                {"from": p, "to": c,
                 "cost": self.edge_cost(p, c, table) if table is not None else None}
                for p, c in sorted(self.g.edges)
            ],
        }
