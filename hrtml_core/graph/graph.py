"""HRT-ML's subtask graph: a DAG of subtasks over a networkx DiGraph.

The graph holds the plan for one soup (one order). It is validated whenever
it is built or revised: a revision that would break it is refused with the
reasons and the graph stays as it was. Statuses change during a trial (the
Manager marks subtasks executing, done or failed); `refresh` derives which
subtasks are ready from their parents.
"""

from __future__ import annotations

import copy
from collections import Counter
from collections.abc import Iterable
from typing import Any

import networkx as nx

from hrtml_core.errors import HrtmlError
from hrtml_core.graph.revisions import (
    AddEmergency,
    AddSubtask,
    InsertHandoff,
    RemoveSubtask,
    Revision,
    SetNotes,
    SetParents,
)
from hrtml_core.graph.subtask import OPEN_STATUSES, Status, Subtask, TaskType
from hrtml_core.kitchen.layout import Layout, Order

UNREACHABLE_COST = 50
"""Edge cost used when no path joins two subtasks' positions (keeps priorities finite)."""

_ALLOWED_TILES: dict[tuple[TaskType, str | None], frozenset[str]] = {
    (TaskType.GETTING, "onion"): frozenset("OX"),
    (TaskType.GETTING, "tomato"): frozenset("TX"),
    (TaskType.GETTING, "dish"): frozenset("DX"),
    (TaskType.GETTING, "soup"): frozenset("PX"),
    (TaskType.PUTTING, "onion"): frozenset("PX"),
    (TaskType.PUTTING, "tomato"): frozenset("PX"),
    (TaskType.PUTTING, "dish"): frozenset("X"),
    (TaskType.PUTTING, "soup"): frozenset("SX"),
    (TaskType.OPERATING, None): frozenset("P"),
}
_TILE_WORDS = {"O": "onion dispenser", "T": "tomato dispenser", "D": "dish dispenser",
               "X": "counter", "P": "pot", "S": "serving window"}

_FINISHED = frozenset({Status.SUCCESS})
_KEEP = frozenset({Status.SUCCESS, Status.EXECUTING, Status.EMERGENCY})


class GraphError(HrtmlError):
    """A graph or revision that is refused; `reasons` says why."""

    def __init__(self, reasons: list[str]) -> None:
        self.reasons = reasons
        super().__init__("; ".join(reasons))


def allowed_tiles(task_type: TaskType, item: str | None) -> frozenset[str]:
    """Tile characters a subtask of this type and item may target."""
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
            elif layout.positions[t].tile.value not in allowed:
                kinds = " or ".join(sorted(_TILE_WORDS[c] for c in allowed))
                reasons.append(f"subtask {s.id} ({s.name}) targets position {t}, a "
                               f"{layout.positions[t].kind}; expected a {kinds}")
    if reasons:
        return reasons
    g = _digraph(subtasks)
    if not nx.is_directed_acyclic_graph(g):
        cycle = nx.find_cycle(g)
        reasons.append("the graph has a cycle: " + " -> ".join(str(a) for a, _ in cycle))
        return reasons
    if order is not None:
        problem = _coverage_problem(subtasks, g, layout, order)
        if problem:
            reasons.append(problem)
    return reasons


def _digraph(subtasks: Iterable[Subtask]) -> nx.DiGraph:
    g = nx.DiGraph()
    for s in subtasks:
        g.add_node(s.id)
    for s in subtasks:
        for p in s.parents:
            g.add_edge(p, s.id)
    return g


def _targets_tile(s: Subtask, layout: Layout, tile: str) -> bool:
    return any(layout.positions[t].tile.value == tile for t in s.targets)


def _coverage_problem(subtasks: list[Subtask], g: nx.DiGraph, layout: Layout,
                      order: Order) -> str | None:
    """Why the graph does not make and serve the order's soup, or None."""
    by_id = {s.id: s for s in subtasks}
    need = Counter(order.ingredients)
    serves = [s for s in subtasks if s.task_type == TaskType.PUTTING and s.item == "soup"
              and _targets_tile(s, layout, "S")]
    if not serves:
        return "no subtask serves the soup (PUTTING soup on a serving window)"
    for serve in serves:
        above = nx.ancestors(g, serve.id)
        plates = [by_id[i] for i in above if by_id[i].task_type == TaskType.GETTING
                  and by_id[i].item == "soup" and _targets_tile(by_id[i], layout, "P")]
        for plate in plates:
            before_plate = nx.ancestors(g, plate.id)
            has_dish = any(by_id[i].task_type == TaskType.GETTING and by_id[i].item == "dish"
                           for i in before_plate)
            cooks = [by_id[i] for i in before_plate if by_id[i].task_type == TaskType.OPERATING]
            for cook in cooks:
                puts = Counter(by_id[i].item for i in nx.ancestors(g, cook.id)
                               if by_id[i].task_type == TaskType.PUTTING
                               and by_id[i].item in need
                               and _targets_tile(by_id[i], layout, "P"))
                if has_dish and all(puts[k] >= n for k, n in need.items()):
                    return None
    return (f"the graph does not cover the recipe ({order.describe()}) through to serving: "
            "serving needs a soup plated from a pot with a dish, after cooking started on "
            "a pot that got every ingredient")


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
        self.g = _digraph(self._nodes.values())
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
            notes.extend(_apply_one(items, rev, self.layout))
        candidate = list(items.values())
        reasons = validate(candidate, self.layout, self.order)
        if reasons:
            raise GraphError(reasons)
        self._set(candidate)
        return notes

    def copy(self) -> SubtaskGraph:
        return copy.deepcopy(self)

    # -------------------------------------------------------------- costs --
    def edge_cost(self, parent: int, child: int, table: Any) -> int:
        """Cheapest action cost from doing `parent` to doing `child` (HRT-ML's edge cost).

        `table` is a planner cost table (`hrtml_core.planning.costs.cost_table`).
        """
        a, b = self._nodes[parent], self._nodes[child]
        best: int | None = None
        for s in a.targets:
            for t in b.targets:
                v = table.between(s, t)
                if v is not None and (best is None or v < best):
                    best = v
        return UNREACHABLE_COST if best is None else best

    def compute_priorities(self, table: Any) -> None:
        """Priority = largest accumulated edge cost from the node to a sink."""
        for node_id in reversed(list(nx.topological_sort(self.g))):
            kids = list(self.g.successors(node_id))
            self._nodes[node_id].priority = float(max(
                (self.edge_cost(node_id, k, table) + self._nodes[k].priority for k in kids),
                default=0,
            ))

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


def _apply_one(items: dict[int, Subtask], rev: Revision, layout: Layout) -> list[str]:
    """Apply one revision to a working copy of the nodes; GraphError if it cannot apply."""
    def need(i: int) -> Subtask:
        if i not in items:
            raise GraphError([f"no subtask {i} (ids: {sorted(items)})"])
        return items[i]

    if isinstance(rev, AddSubtask | AddEmergency):
        node = rev.subtask.model_copy(deep=True)
        if node.id in items:
            raise GraphError([f"subtask id {node.id} is already used"])
        if isinstance(rev, AddEmergency):
            node.status = Status.EMERGENCY
            node.parents = []
        else:
            node.status = Status.UNKNOWN
            for child in rev.children:
                need(child).parents.append(node.id)
        items[node.id] = node
        kind = "temporary subtask" if isinstance(rev, AddEmergency) else "subtask"
        return [f"added {kind} {node.id} ({node.name})"]
    if isinstance(rev, RemoveSubtask):
        gone = need(rev.id)
        del items[rev.id]
        for s in items.values():
            if rev.id in s.parents:
                s.parents = [p for p in s.parents if p != rev.id]
                s.parents += [p for p in gone.parents if p not in s.parents]
        return [f"removed subtask {rev.id} ({gone.name})"]
    if isinstance(rev, SetParents):
        need(rev.id).parents = list(dict.fromkeys(rev.parents))
        return [f"subtask {rev.id} now waits for {rev.parents or 'nothing'}"]
    if isinstance(rev, SetNotes):
        for i in rev.ids:
            node = need(i)
            node.notes = rev.notes
            if rev.preferred is not None:
                node.preferred = rev.preferred
        who = f" ({rev.preferred})" if rev.preferred else ""
        return [f"notes on {rev.ids}: {rev.notes}{who}"]
    if isinstance(rev, InsertHandoff):
        return _handoff(items, rev, layout, need)
    raise GraphError([f"unknown revision {rev!r}"])


def _handoff(items: dict[int, Subtask], rev: InsertHandoff, layout: Layout, need) -> list[str]:
    get = need(rev.after)
    if get.task_type != TaskType.GETTING or get.item is None:
        raise GraphError([f"a hand-off goes after a GETTING subtask; {rev.after} is "
                          f"{get.task_type.value}"])
    if not 0 <= rev.counter < len(layout.positions) or \
            layout.positions[rev.counter].tile.value != "X":
        raise GraphError([f"position {rev.counter} is not a counter"])
    kids = [s for s in items.values() if rev.after in s.parents
            and s.task_type == TaskType.PUTTING and s.item == get.item]
    if not kids:
        raise GraphError([f"nothing puts the {get.item} of subtask {rev.after} anywhere"])
    nxt = max(items) + 1
    item = get.item
    put = Subtask(id=nxt, name=f"Put {item} on counter {rev.counter}",
                  task_type=TaskType.PUTTING, item=item, targets=[rev.counter],
                  parents=[rev.after], preferred=rev.giver, soup=get.soup,
                  notes=f"hand-off: {rev.giver} puts it here" if rev.giver else "")
    take = Subtask(id=nxt + 1, name=f"Get {item} from counter {rev.counter}",
                   task_type=TaskType.GETTING, item=item, targets=[rev.counter],
                   parents=[nxt], preferred=rev.taker, soup=get.soup,
                   notes=f"hand-off: {rev.taker} takes it from here" if rev.taker else "")
    items[put.id] = put
    items[take.id] = take
    if rev.giver is not None:
        get.preferred = rev.giver
    for kid in kids:
        kid.parents = [take.id if p == rev.after else p for p in kid.parents]
        if rev.taker is not None:
            kid.preferred = rev.taker
    return [f"inserted hand-off of the {item} through counter {rev.counter}: "
            f"subtasks {put.id} and {take.id}"]
