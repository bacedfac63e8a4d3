"""The rules backend's proactive suggestions, from planner costs.

HRT-ML's Coordinator looks for (1) the costliest edges of the graph and a
counter where the two chefs could hand an item over to shorten them, and
(2) an assignment habit that keeps the chefs out of each other's way. Both
come back as one short sentence each; the hand-off also as graph revisions
the human can accept.
"""

from __future__ import annotations

from dataclasses import dataclass

from hrtml_core.graph.revisions import InsertHandoff, SetNotes
from hrtml_core.graph.subtask import Status, TaskType
from hrtml_core.reasoning.requests import Situation, SuggestionAnswer

_PLURAL = {"onion": "onions", "tomato": "tomatoes", "dish": "dishes"}

MIN_SAVING = 3
"""Actions a hand-off must save per item before it is worth suggesting."""


@dataclass
class Handoff:
    get_ids: list[int]
    item: str
    counter: int
    giver: str
    taker: str
    saving: int


def _best_cost(costs, sources: list[int], targets: list[int]) -> int | None:
    vals = [v for s in sources for t in targets if (v := costs.between(s, t)) is not None]
    return min(vals) if vals else None


def _reach(costs, cell, target: int) -> int | None:
    return costs.cell_cost(cell, target) if cell in costs.index else None


def find_handoff(s: Situation) -> Handoff | None:
    """The counter hand-off that most shortens the costliest get -> put route, if any."""
    graph, costs, layout = s.graph, s.costs, s.layout
    if graph is None:
        return None
    counters = [p.id for p in layout.counters if p.cell not in s.state.objects]
    cells = {"robot": s.state.chefs[s.robot].cell, "human": s.state.chefs[s.human].cell}
    already = {n.targets[0] for n in graph.subtasks
               if n.name.startswith("Put ") and "counter" in n.name}
    best: Handoff | None = None
    groups: dict[tuple[str, tuple[int, ...], tuple[int, ...]], list[int]] = {}
    for node in graph.subtasks:
        if node.task_type != TaskType.GETTING or node.status == Status.SUCCESS or \
                node.item not in ("onion", "tomato", "dish"):
            continue
        if any(layout.positions[t].is_counter for t in node.targets):
            continue  # already taken from a counter
        kids = [k for k in graph.subtasks if node.id in k.parents
                and k.task_type in (TaskType.PUTTING, TaskType.GETTING)]
        kid_targets = tuple(sorted({t for k in kids for t in k.targets}))
        if not kids or not kid_targets:
            continue
        groups.setdefault((node.item, tuple(node.targets), kid_targets), []).append(node.id)
    for (item, sources, dests), ids in groups.items():
        direct = _best_cost(costs, list(sources), list(dests))
        for c in counters:
            if c in already:
                continue
            for giver, taker in (("robot", "human"), ("human", "robot")):
                # The giver must reach the source and the counter; the taker the counter and dest.
                if _reach(costs, cells[giver], c) is None or _reach(costs, cells[taker], c) is None:
                    continue
                a = _best_cost(costs, list(sources), [c])
                b = _best_cost(costs, [c], list(dests))
                if a is None or b is None:
                    continue
                if min((_reach(costs, cells[giver], t) or 10**6) for t in sources) >= 10**6:
                    continue
                if min((_reach(costs, cells[taker], t) or 10**6) for t in dests) >= 10**6:
                    continue
                # Each chef walks its half in parallel: the route now takes max(a, b).
                base = direct if direct is not None else 2 * (a + b)
                saving = base - max(a, b)
                if saving >= MIN_SAVING and (best is None or saving > best.saving):
                    best = Handoff(ids, item, c, giver, taker, saving)
    return best


def find_habit(s: Situation) -> tuple[str, SetNotes] | None:
    """Split the work by station so the chefs cross paths less: ingredients vs dishes."""
    graph, costs = s.graph, s.costs
    if graph is None:
        return None
    cells = {"robot": s.state.chefs[s.robot].cell, "human": s.state.chefs[s.human].cell}
    open_nodes = [n for n in graph.subtasks if n.status != Status.SUCCESS and not n.temporary]
    ingredient = [n for n in open_nodes if n.item in ("onion", "tomato")
                  and n.task_type == TaskType.GETTING and n.preferred is None]
    serving = [n for n in open_nodes if n.item in ("dish", "soup") and n.preferred is None]
    if not ingredient or not serving:
        return None

    def total(who: str, nodes) -> int:
        out = 0
        for n in nodes:
            vals = [v for t in n.targets if (v := _reach(costs, cells[who], t)) is not None]
            out += min(vals) if vals else 10**4
        return out

    split_a = total("human", ingredient) + total("robot", serving)
    split_b = total("robot", ingredient) + total("human", serving)
    if split_a <= split_b:
        human_nodes, human_words, robot_words = ingredient, "the ingredients", "dishes and serving"
    else:
        human_nodes, human_words, robot_words = serving, "dishes and serving", "the ingredients"
    sentence = (f"To stay out of each other's way, how about you handle {human_words} "
                f"and I take care of {robot_words}?")
    rev = SetNotes(ids=[n.id for n in human_nodes], notes=f"human handles {human_words}",
                   preferred="human")
    return sentence, rev


def suggest(s: Situation) -> SuggestionAnswer:
    handoff = find_handoff(s)
    habit = find_habit(s)
    revisions = []
    if handoff is not None:
        pos = s.layout.position(handoff.counter)
        you = "you" if handoff.giver == "human" else "I"
        them = "I" if handoff.giver == "human" else "you"
        coordinator = (f"{you.capitalize()} could leave the {_PLURAL[handoff.item]} on the counter at "
                       f"{pos.cell} and {them} take them from there: about {handoff.saving} "
                       f"steps less each time.")
        revisions = [InsertHandoff(after=i, counter=handoff.counter, giver=handoff.giver,
                                   taker=handoff.taker) for i in handoff.get_ids]
    else:
        coordinator = "Our routes look short already; let's keep the current plan."
    preference = habit[0] if habit else ""
    if habit and handoff is None:
        revisions = [habit[1]]
    return SuggestionAnswer(coordinator_suggestion=coordinator[:200],
                            preference_suggestion=preference[:200], revisions=revisions)
