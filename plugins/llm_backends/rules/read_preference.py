"""Reading query type 2, preferences: who should do which subtasks ("I'll get the onions").

A message that gives one kind of subtask to both chefs is a contradiction,
answered with a question instead.
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.clauses import Clause, doer_of, mention_list
from hrtml_plugins.llm_backends.rules.lexicon import SPECIFIC_ACTIONS
from hrtml_plugins.llm_backends.rules.meaning import (
    Assignment,
    Intent,
    Understanding,
    describe_work,
    matches,
    plural_items,
)
from hrtml_plugins.llm_backends.rules.places import Mention
from hrtml_plugins.llm_backends.rules.scene import Scene, other

from hrtml_core.graph.subtask import TaskType
from hrtml_core.kitchen.layout import Tile


def read_preference(message: str, clauses: list[Clause], mentions: list[Mention],
                    ctx: Scene, forced: bool) -> Understanding | str | None:
    """2: who should do which subtasks ("I'll get the onions", "you do the dishes")."""
    assignments: list[Assignment] = []
    unowned: list[Clause] = []
    for c in clauses:
        if not c.content:
            continue
        if c.subject == "we" or (c.subject is None and not c.actions):
            unowned.append(c)
            continue
        doer = doer_of(c)
        if doer is None:
            continue
        if c.subject is None and not forced and not (c.plural or c.habit or c.everything
                                                     or c.rest or "do" in c.actions):
            continue  # a bare imperative about one thing is a request, not a preference
        if doer == "robot" and not c.habit and not forced and \
                set(c.actions) & SPECIFIC_ACTIONS == {"bring"} and c.to_me:
            continue  # "bring me onions" is a request
        who = other(doer) if c.negated else doer
        places = mention_list(c, mentions)
        stations = list(dict.fromkeys(c.stations))
        if not c.items and not set(c.actions) & SPECIFIC_ACTIONS:
            stations += [m.station for m in places if m.kind in ("at", "near") and m.station]
            stations += [(m.tile,) for m in places if m.tile is not None and m.on_station
                         and not m.error]
        assignments.append(Assignment(
            who=who, items=c.items,
            actions=[a for a in c.actions if a in SPECIFIC_ACTIONS],
            stations=list(dict.fromkeys(stations)), everything=c.everything, rest=c.rest,
            skill=c.skill and not c.negated,
            counters=any(m.counter_like for m in places)))
    if not assignments:
        # "let's both do the onions", or a bare "the dishes" said to be a preference
        asked = [c for c in unowned if c.subject == "we" or forced]
        if asked:
            c = asked[0]
            return f"Who should {describe_work(c.items, c.actions, c.stations)}: you or me?"
        return None
    unique: list[Assignment] = []
    for a in assignments:
        same = next((b for b in unique if b.model_dump(exclude={"skill"}) ==
                     a.model_dump(exclude={"skill"})), None)
        if same is None:
            unique.append(a)
        else:
            same.skill = same.skill or a.skill
    assignments = unique
    clash = _contradiction(assignments, ctx)
    if clash:
        return f"You gave {clash} to both of us. Who should do it: you or me?"
    return Understanding(message=message, query_type=2, intent=Intent.PREFERENCE,
                         assignments=assignments, who=assignments[0].who)


# -- contradictions -----------------------------------------------------------

_CATEGORIES: tuple[tuple[TaskType, str | None, Tile], ...] = (
    (TaskType.GETTING, "onion", Tile.ONION), (TaskType.PUTTING, "onion", Tile.POT),
    (TaskType.GETTING, "tomato", Tile.TOMATO), (TaskType.PUTTING, "tomato", Tile.POT),
    (TaskType.OPERATING, None, Tile.POT), (TaskType.GETTING, "dish", Tile.DISH),
    (TaskType.GETTING, "soup", Tile.POT), (TaskType.PUTTING, "soup", Tile.SERVING),
)
"""The kinds of subtask of the standard graph: (type, item, tile of its targets)."""


def _contradiction(assignments: list[Assignment], ctx: Scene) -> str | None:
    """A kind of subtask given to both chefs in one message, described, or None."""
    for i, a in enumerate(assignments):
        for b in assignments[i + 1:]:
            if a.who == b.who or a.rest or b.rest:
                continue
            for task_type, item, tile in _CATEGORIES:
                if matches(a, task_type, item, {tile}) and matches(b, task_type, item, {tile}):
                    return ("the " + plural_items(b.items) if b.items and not b.actions
                            else f"\"{b.describe()}\"")
    return None
