"""Applying revisions to a working copy of a graph's subtasks.

`SubtaskGraph.apply` copies its nodes, runs each revision here, then
validates the result as a whole; a revision that cannot apply at all
(unknown id, wrong kind of node) raises GraphError straight away.
"""

from __future__ import annotations

from hrtml_core.graph.revisions import (
    AddEmergency,
    AddSubtask,
    InsertHandoff,
    RemoveSubtask,
    Revision,
    SetNotes,
    SetParents,
)
from hrtml_core.graph.subtask import Status, Subtask, TaskType
from hrtml_core.graph.validation import GraphError
from hrtml_core.kitchen.layout import Layout


def apply_revision(items: dict[int, Subtask], rev: Revision, layout: Layout) -> list[str]:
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
        raise GraphError([(f"a hand-off goes after a GETTING subtask; {rev.after} is "
                           f"{get.task_type.value}")])
    if not 0 <= rev.counter < len(layout.positions) or \
            not layout.positions[rev.counter].is_counter:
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
    return [(f"inserted hand-off of the {item} through counter {rev.counter}: "
             f"subtasks {put.id} and {take.id}")]
