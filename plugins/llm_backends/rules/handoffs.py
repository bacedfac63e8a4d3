"""Revising for query type 1: items routed through a counter, one chef giving, one taking.

One `InsertHandoff` per open GETTING subtask of the item, through the named
counter or, when none was named, the counter both chefs can reach with the
cheapest route from where the item is got to where it goes. Dishes are handed
off with `AddSubtask` + `SetParents` (their next step plates a soup, which
`InsertHandoff` does not cover).
"""

from __future__ import annotations

from collections.abc import Iterable

from hrtml_plugins.llm_backends.rules.lexicon import PLURAL
from hrtml_plugins.llm_backends.rules.meaning import Understanding
from hrtml_plugins.llm_backends.rules.scene import other
from hrtml_plugins.llm_backends.rules.work import Work, counter_near, ids, is_open

from hrtml_core.graph.revisions import AddSubtask, InsertHandoff, SetNotes, SetParents
from hrtml_core.graph.subtask import Role, Subtask, TaskType


def handoff(u: Understanding, w: Work) -> str:
    """One hand-off per open GETTING subtask of each item, through one counter."""
    replies: list[str] = []
    nothing: list[str] = []
    paired = len(u.counters) == len(u.items) > 1  # "onions and dishes on (5, 2) and (6, 2)"
    for k, item in enumerate(u.items):
        gets = _handoff_sources(item, w)
        if not gets:
            nothing.append(item)
            continue
        sources = sorted({t for g in gets for t in g.targets})
        dests = sorted({t for g in gets for k in _children(g, w) for t in k.targets})
        giver, taker = u.giver, u.taker
        if giver is None or taker is None:
            giver, taker = _guess_roles(giver, taker, sources, w)
        counter = u.counters[k] if paired else u.counter
        if counter is None:
            counter = (counter_near(w, "human") if u.near_human
                       else _route_counter(sources, dests, giver, taker, w))
        if counter is None:
            replies.append(f"I found no counter we can both reach to pass the {PLURAL[item]}.")
            continue
        for g in gets:
            if item == "dish":
                _dish_handoff(g, counter, giver, taker, w)
            else:
                w.revisions.append(InsertHandoff(after=g.id, counter=counter, giver=giver,
                                                 taker=taker))
                w.take_id(2)
        goal = _goal_words(item, dests, w)
        where = f"counter {counter}"
        if giver == "robot":
            replies.append(f"I'll put the {PLURAL[item]} on {where} and you take them {goal}.")
        else:
            replies.append(f"You put the {PLURAL[item]} on {where} and I'll take them {goal}.")
    if not w.revisions:
        if nothing:
            return (f"There are no {PLURAL[nothing[0]]} left to get in this plan, so there is "
                    "nothing to pass.")
        return replies[0] if replies else "I found nothing to change."
    return "Okay: " + " ".join(replies)


def _handoff_sources(item: str, w: Work) -> list[Subtask]:
    """Open GETTING subtasks of the item whose next step uses it away from a counter."""
    out = []
    for s in w.graph.subtasks:
        if s.task_type != TaskType.GETTING or s.item != item or not is_open(s):
            continue
        if w.on_counters(s):
            continue  # already the taking side of a hand-off
        if _children(s, w):
            out.append(s)
    return out


def _children(s: Subtask, w: Work) -> list[Subtask]:
    """The subtasks that use what `s` got: put the same item somewhere not a counter
    (for a dish: plate the soup)."""
    kids = [w.graph.get(k) for k in w.graph.children(s.id)]
    if s.item == "dish":
        return [k for k in kids if k.task_type == TaskType.GETTING and k.item == "soup"]
    return [k for k in kids if k.task_type == TaskType.PUTTING and k.item == s.item
            and not w.on_counters(k)]


def _dish_handoff(get: Subtask, counter: int, giver: Role | None, taker: Role | None,
                  w: Work) -> None:
    """A dish goes through a counter: put it there, pick it up, then plate."""
    put_id = w.take_id()
    take_id = w.take_id()
    w.revisions.append(AddSubtask(subtask=Subtask(
        id=put_id, name=f"Put dish on counter {counter}", task_type=TaskType.PUTTING,
        item="dish", targets=[counter], parents=[get.id], preferred=giver, soup=get.soup,
        notes=f"hand-off: {giver} puts it here" if giver else "")))
    w.revisions.append(AddSubtask(subtask=Subtask(
        id=take_id, name=f"Get dish from counter {counter}", task_type=TaskType.GETTING,
        item="dish", targets=[counter], parents=[put_id], preferred=taker, soup=get.soup,
        notes=f"hand-off: {taker} takes it from here" if taker else "")))
    for kid in _children(get, w):
        parents = [take_id if p == get.id else p for p in kid.parents]
        w.revisions.append(SetParents(id=kid.id, parents=parents))
        if taker:
            w.revisions.append(SetNotes(ids=[kid.id], notes=f"{taker} plates with the dish "
                                        f"from counter {counter}", preferred=taker))
    if giver:
        w.revisions.append(SetNotes(ids=[get.id], notes=f"{giver} gets the dish for the "
                                    f"hand-off on counter {counter}", preferred=giver))


def _guess_roles(giver: Role | None, taker: Role | None, sources: list[int],
                 w: Work) -> tuple[Role, Role]:
    """Who gives when the human did not say: the chef nearer to where the item comes from."""
    if giver is not None:
        return giver, other(giver)
    if taker is not None:
        return other(taker), taker

    def near(who: Role) -> int:
        costs = [w.reach(who, s) for s in sources]
        return min((c for c in costs if c is not None), default=10_000)

    return ("robot", "human") if near("robot") <= near("human") else ("human", "robot")


def _route_counter(sources: list[int], dests: list[int], giver: Role, taker: Role,
                   w: Work) -> int | None:
    """The empty counter both chefs reach with the cheapest source -> counter -> goal route.

    Ties go to the counter that splits the route most evenly, then to the one
    nearest both chefs, then to the lower id.
    """
    best: tuple[int, ...] | None = None
    choice: int | None = None
    for pid in ids(w.layout.counters):
        if w.occupied(pid) or not w.both_reach(pid):
            continue
        first = _cheapest(w.costs.between(s, pid) for s in sources)
        second = _cheapest(w.costs.between(pid, d) for d in dests)
        if first is None or second is None:
            continue
        chefs = (w.reach(giver, pid) or 0) + (w.reach(taker, pid) or 0)
        key = (first + second, max(first, second), chefs, pid)
        if best is None or key < best:
            best, choice = key, pid
    return choice


def _cheapest(values: Iterable[int | None]) -> int | None:
    known = [v for v in values if v is not None]
    return min(known) if known else None


def _goal_words(item: str, dests: list[int], w: Work) -> str:
    where = [w.layout.positions[d] for d in dests]
    if item == "dish":
        return "to plate the soup"
    if where and all(p.is_serving for p in where):
        return "to the serving window"
    if where and all(p.is_pot for p in where):
        return "to the pot"
    return "on from there"
