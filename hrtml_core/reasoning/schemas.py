r"""Answer schemas built from the situation: an answer can only name what exists now.

The response models (requests.py) say what shape an answer has; these JSON schemas say,
for one request, which values it may hold: subtask ids, position ids, task types, chef
names and query types are enums of the values that exist right now. A backend that
decodes under a schema (the ``local`` backend's guided decoder, llama.cpp grammars,
structured outputs) then cannot name a subtask that is not in the graph, a counter that
is not there or a chef that does not exist. The game checks (checks.py) still run: a
revision that would break the recipe is refused as before, only more rarely.

The schemas use a small subset of JSON schema that a decoder can follow token by token:
``const``, ``enum``, objects (every property required, in order, no others), strings with
``maxLength`` (and, for a text that must not be blank, ``minLength`` 1 and the pattern
``\S``), arrays with ``items`` or ``prefixItems`` and item counts, and ``anyOf`` of
objects told apart by their leading properties (each a ``const`` or ``enum``).
:func:`admits` checks a value against such a schema (tests, and the decoder's own check).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from hrtml_core.graph.progress import finishes
from hrtml_core.graph.revisions import RemoveSubtask
from hrtml_core.graph.subtask import Status, TaskType
from hrtml_core.graph.validation import GraphError, allowed_tiles
from hrtml_core.reasoning.checks import takeable
from hrtml_core.reasoning.ranking import best_first
from hrtml_core.reasoning.requests import RequestKind, Situation

Schema = dict[str, Any]

ROLES = ["robot", "human"]
TEXT = 100
"""Characters of a free sentence (reply, instruction, suggestion, question)."""
NAME = 32
"""Characters of a new subtask's name."""


def const(value: Any) -> Schema:
    return {"const": value}


def enum(values: list[Any]) -> Schema:
    """One of `values`; a single value is a const, none at all is an error (no answer)."""
    values = list(dict.fromkeys(_freeze(v) for v in values))
    values = [_thaw(v) for v in values]
    if not values:
        raise ValueError("an enum needs at least one value")
    return const(values[0]) if len(values) == 1 else {"enum": values}


SOME_TEXT = r"\S"
"""The one ``pattern`` of the subset: a string that is not blank."""


def text(max_length: int = TEXT, required: bool = False) -> Schema:
    """A string of at most `max_length` characters; `required`: not blank."""
    schema: Schema = {"type": "string", "maxLength": max_length}
    if required:
        schema |= {"minLength": 1, "pattern": SOME_TEXT}
    return schema


def obj(**properties: Schema) -> Schema:
    """An object with exactly these properties, all required, in this order."""
    return {"type": "object", "properties": properties, "required": list(properties),
            "additionalProperties": False}


def array(items: Schema, min_items: int = 0, max_items: int = 8) -> Schema:
    return {"type": "array", "items": items, "minItems": min_items,
            "maxItems": max(min_items, max_items)}


def one_of(branches: list[Schema]) -> Schema:
    return branches[0] if len(branches) == 1 else {"anyOf": branches}


def _freeze(v: Any) -> Any:
    return tuple(_freeze(x) for x in v) if isinstance(v, list) else v


def _thaw(v: Any) -> Any:
    return [_thaw(x) for x in v] if isinstance(v, tuple) else v


# ------------------------------------------------------------- per kind ----

def _classify(s: Situation) -> Schema:
    return one_of([obj(query_type=enum([1, 2, 3]), question=const("")),
                   obj(query_type=const(0), question=text(required=True))])


def reaches(s: Situation, who: str, pid: int) -> bool:
    """Whether the chef can get to work at position `pid` from where it stands now."""
    return s.costs.cell_cost(s.state.chefs[s.chef_index(who)].cell, pid) is not None


def _both_busy(options: dict[str, list[int]], robot: int | None, human: int | None) -> bool:
    """Whether (robot, human) is a pair in which neither takes the other's subtask and
    nobody is left idle while something it could take is left over."""
    if robot is not None and robot == human:
        return False
    if robot is None and any(r != human for r in options["robot"]):
        return False
    return human is not None or not any(h != robot for h in options["human"])


ASSIGN_CHOICES = 3
"""Subtasks per free chef the assign schema admits: the best-ranked of those it may take."""


def _assign(s: Situation) -> Schema:
    """Per free chef one of the few best-ranked subtasks it may take now, never the same
    to both.

    What a chef may take is the Manager's rule (`checks.takeable`: ready, its hands fit,
    it can reach it; for the robot also a step the free human prefers, as the rules
    weigh it); of those, the `ASSIGN_CHOICES` best by the rules' ranking
    (`reasoning.ranking`: this soup first, a step that leads on, priority, cost) are
    admitted, and the model chooses among them. A chef is left without one (null) only
    when nothing is left that it could take, so nobody waits while there is work.
    """
    graph = s.graph
    taken = s.taken
    options: dict[str, list[int]] = {}
    for who in ROLES:
        ids: list[int] = []
        if graph is not None and who in s.free:
            mine = takeable(s, who, taken, preferences=who == "human")
            ids = [n.id for n in best_first(mine, who, graph)]
        options[who] = ids
    branches = []
    for robot in [*options["robot"][:ASSIGN_CHOICES], None]:
        others = [h for h in options["human"] if h != robot][:ASSIGN_CHOICES]
        human = [h for h in [*others, None] if _both_busy(options, robot, h)]
        if human:
            branches.append(obj(robot_subtask=const(robot), human_subtask=enum(human),
                                instruction=text(80)))
    return one_of(branches)


def _judge(s: Situation) -> Schema:
    graph = s.graph
    events = [e for e in s.events if e.chef is not None]
    ids = []
    if graph is not None:
        ids = [n.id for n in graph.subtasks
               if n.status in (Status.READY_TO_EXECUTE, Status.EXECUTING, Status.EMERGENCY)
               and any(finishes(e, n) for e in events)]
    if not ids:
        return obj(finished_subtask_ids=const([]))
    return obj(finished_subtask_ids=array(enum(ids), 0, min(len(ids), len(events))))


def _position_ids(s: Situation, task_type: TaskType, item: str | None) -> list[int]:
    tiles = allowed_tiles(task_type, item)
    return [p.id for p in s.layout.positions if p.tile in tiles]


def subtask_schema(s: Situation, new_id: int) -> Schema:
    """A new subtask (add, emergency): a branch per task type and item, targets that fit."""
    items = sorted(set(s.order.ingredients if s.order else ("onion",)) | {"dish", "soup"})
    tail = {"name": text(NAME), "preferred": enum([*ROLES, None]), "notes": text(60)}
    branches = []
    for task_type in (TaskType.GETTING, TaskType.PUTTING):
        for item in items:
            targets = _position_ids(s, task_type, item)
            if targets:
                branches.append(obj(task_type=const(task_type.value), item=const(item),
                                    id=const(new_id), targets=array(enum(targets), 1, 3),
                                    **tail))
    pots = _position_ids(s, TaskType.OPERATING, None)
    if pots:
        branches.append(obj(task_type=const(TaskType.OPERATING.value), item=const(None),
                            id=const(new_id), targets=array(enum(pots), 1, 3), **tail))
    cells = [list(c) for c in s.layout.free_cells]
    branches.append(obj(task_type=const(TaskType.MOVING.value), item=const(None),
                        id=const(new_id), destination=enum(cells), **tail))
    return one_of(branches)


def _new_id(s: Situation) -> int:
    return max((n.id for n in s.graph.subtasks), default=-1) + 1 if s.graph else 0


HANDOFF_DETOUR = 0
"""Actions a handoff's counter may add to the item's way from where it is fetched to
where it goes (a counter off the way makes both chefs walk for nothing)."""


def _cheapest(values: Any) -> int | None:
    known = [v for v in values if v is not None]
    return min(known) if known else None


def _legs(s: Situation, get: Any, dests: list[int], counter: int
          ) -> tuple[int, int, int] | None:
    """(direct, via, on): the actions from `get`'s targets to `dests` straight, from them
    to `counter`, and from `counter` on to `dests`; None when one way does not exist."""
    direct = _cheapest(s.costs.between(a, d) for a in get.targets for d in dests)
    via = _cheapest(s.costs.between(a, counter) for a in get.targets)
    on = _cheapest(s.costs.between(counter, d) for d in dests)
    if direct is None or via is None or on is None:
        return None
    return direct, via, on


def _handoff_counters(s: Situation, get: Any, puts: list[Any], counters: list[int]) -> list[int]:
    """The counters on the way of `get`'s item to where its puts take it."""
    dests = [t for k in puts for t in k.targets]
    keep = []
    for c in counters:
        legs = _legs(s, get, dests, c)
        if legs is not None and legs[1] + legs[2] <= legs[0] + HANDOFF_DETOUR:
            keep.append(c)
    return keep


def _handoff_op(s: Situation) -> Schema | None:
    """Hand-offs after a GETTING subtask whose item something puts, over an empty
    counter both chefs reach that lies on the item's way (a branch per subtask and
    direction: one chef gives, the other takes)."""
    graph = s.graph
    if graph is None:
        return None
    counters = [p.id for p in s.layout.counters if p.cell not in s.state.objects
                and all(reaches(s, who, p.id) for who in ROLES)]
    branches = []
    for n in graph.subtasks:
        if n.task_type != TaskType.GETTING or not n.item or n.status == Status.SUCCESS:
            continue
        puts = [k for k in graph.subtasks if n.id in k.parents
                and k.task_type == TaskType.PUTTING and k.item == n.item]
        near = _handoff_counters(s, n, puts, counters) if puts else []
        if near:
            branches += [obj(op=const("handoff"), after=const(n.id), giver=const(giver),
                             taker=const(taker), counter=enum(near))
                         for giver, taker in (("robot", "human"), ("human", "robot"))]
    return one_of(branches) if branches else None


def _branches(schema: Schema | None) -> list[Schema]:
    return [] if schema is None else schema.get("anyOf", [schema])


def _notes_op(ids: list[int]) -> Schema:
    return obj(op=const("notes"), ids=array(enum(ids), 1, 4), notes=text(60),
               preferred=enum(ROLES))


def _removable(s: Situation) -> list[int]:
    """Subtasks whose removal leaves a graph the game accepts (the recipe still done)."""
    assert s.graph is not None
    keep = []
    for n in s.graph.subtasks:
        try:
            s.graph.copy().apply([RemoveSubtask(id=n.id)])
        except GraphError:
            continue
        keep.append(n.id)
    return keep


def revision_ops(s: Situation, query_type: int | None) -> list[Schema]:
    """The revision operations an answer of this query type may hold, with existing ids."""
    ids = [n.id for n in s.graph.subtasks] if s.graph is not None else []
    if not ids:
        return []
    if query_type == 2:
        return [_notes_op(ids)]
    if query_type == 3:
        return [obj(op=const("emergency"), subtask=subtask_schema(s, _new_id(s)))]
    removable = _removable(s)
    ops = [obj(op=const("add"), subtask=subtask_schema(s, _new_id(s)),
               children=array(enum(ids), 0, 3)),
           *([obj(op=const("remove"), id=enum(removable))] if removable else []),
           obj(op=const("set_parents"), id=enum(ids), parents=array(enum(ids), 0, 3))]
    return [*_branches(_handoff_op(s)), *ops]


def _revise(s: Situation) -> Schema:
    ops = revision_ops(s, s.query_type)
    least = 1 if s.query_type in (2, 3) and ops else 0
    most = 2 if s.query_type == 2 else 1  # one structural change: new ids cannot clash
    revisions = array(one_of(ops), least, most) if ops else const([])
    return obj(revisions=revisions, reply=text(required=True))  # the robot answers something


MIN_SAVING = 3
"""Actions a suggested hand-off must take off its item's way (the rules backend's bar):
with the two chefs each walking their half at once, the way then takes its longer half."""


def _saving(s: Situation, get: Any, dests: list[int], counter: int) -> int | None:
    """Actions a hand-off over `counter` takes off the way from `get` to `dests`."""
    legs = _legs(s, get, dests, counter)
    return None if legs is None else legs[0] - max(legs[1], legs[2])


def suggested_handoffs(s: Situation) -> list[Schema]:
    """Hand-offs worth suggesting: after a GETTING subtask (not already from a counter)
    whose item something puts, over an empty counter where the giver, who reaches the
    item, leaves it and the taker, who reaches where it goes, takes it, saving at least
    `MIN_SAVING` actions. A branch per subtask and direction; none where no way is long
    enough to shorten (then "no change" is the sensible suggestion)."""
    graph = s.graph
    if graph is None:
        return []
    counters = [p.id for p in s.layout.counters if p.cell not in s.state.objects]
    branches = []
    for n in graph.subtasks:
        if n.task_type != TaskType.GETTING or not n.item or n.status == Status.SUCCESS \
                or any(s.layout.positions[t].is_counter for t in n.targets):
            continue
        dests = [t for k in graph.subtasks if n.id in k.parents
                 and k.task_type == TaskType.PUTTING and k.item == n.item for t in k.targets]
        for giver, taker in (("robot", "human"), ("human", "robot")):
            if not any(reaches(s, giver, t) for t in n.targets) \
                    or not any(reaches(s, taker, d) for d in dests):
                continue
            good = [c for c in counters if reaches(s, giver, c) and reaches(s, taker, c)
                    and (_saving(s, n, dests, c) or 0) >= MIN_SAVING]
            if good:
                branches.append(obj(op=const("handoff"), after=const(n.id),
                                    giver=const(giver), taker=const(taker),
                                    counter=enum(good)))
    return branches


def _suggest(s: Situation) -> Schema:
    """Up to two changes: hand-offs worth making (`suggested_handoffs`), a split of the
    work as notes; or none (``[]``), a real answer where nothing would help."""
    ops = suggested_handoffs(s)
    if s.graph is not None and s.graph.subtasks:
        ops.append(_notes_op([n.id for n in s.graph.subtasks]))
    revisions = array(one_of(ops), 0, 2) if ops else const([])
    return obj(coordinator_suggestion=text(required=True), preference_suggestion=text(),
               revisions=revisions)  # a suggestion says something


def _step(s: Situation, sid: int, task_type: TaskType, item: str | None,
          targets: Schema, parents: list[int], name: str) -> Schema:
    return obj(id=const(sid), name=const(name), task_type=const(task_type.value),
               item=const(item), targets=targets, parents=const(parents))


def _generate(s: Situation) -> Schema:
    """The procedure as a schema: a get and a put per ingredient, cook, dish, plate, serve.

    What is left to the model is where each ingredient and the dish are fetched (which
    dispensers a get may use); the steps, their names, ids and parents follow from the
    recipe, and the pots are all of them (a soup is cooked where its ingredients went).
    A graph the game accepts is then certain, and cheap to write (few choices), at the
    price of the model's freedom: a model that could plan better is held to this shape.
    """
    ingredients = list(s.order.ingredients) if s.order else []
    pots = [p.id for p in s.layout.pots]
    steps: list[Schema] = []
    puts = []
    for item in ingredients:
        get = len(steps)
        where = [p.id for p in s.layout.dispensers(item)] or [p.id for p in s.layout.counters]
        steps.append(_step(s, get, TaskType.GETTING, item, array(enum(where), 1, len(where)),
                           [], f"Get {item}"))
        steps.append(_step(s, get + 1, TaskType.PUTTING, item, const(pots), [get],
                           f"Put {item} in pot"))
        puts.append(get + 1)
    cook = len(steps)
    dishes = [p.id for p in s.layout.dispensers("dish")] or [p.id for p in s.layout.counters]
    steps.append(_step(s, cook, TaskType.OPERATING, None, const(pots), puts, "Start cooking"))
    steps.append(_step(s, cook + 1, TaskType.GETTING, "dish",
                       array(enum(dishes), 1, len(dishes)), [cook], "Get dish"))
    steps.append(_step(s, cook + 2, TaskType.GETTING, "soup", const(pots), [cook, cook + 1],
                       "Get soup from pot"))
    serving = [p.id for p in s.layout.serving]
    steps.append(_step(s, cook + 3, TaskType.PUTTING, "soup", const(serving), [cook + 2],
                       "Serve soup"))
    return obj(subtasks={"type": "array", "prefixItems": steps, "items": False,
                         "minItems": len(steps), "maxItems": len(steps)})


BUILDERS: dict[RequestKind, Callable[[Situation], Schema]] = {
    RequestKind.GENERATE_GRAPH: _generate,
    RequestKind.CLASSIFY: _classify,
    RequestKind.REVISE: _revise,
    RequestKind.SUGGEST: _suggest,
    RequestKind.ASSIGN: _assign,
    RequestKind.JUDGE: _judge,
}


def answer_schema(kind: RequestKind, situation: Situation) -> Schema:
    """The JSON schema of an answer to `kind` in `situation`, with enums of what exists."""
    return BUILDERS[kind](situation)


# ------------------------------------------------------------- checking ----

def admits(schema: Schema, value: Any) -> bool:
    """Whether `value` (parsed JSON) is one the schema admits (the subset above)."""
    if "const" in schema:
        return _same(value, schema["const"])
    if "enum" in schema:
        return any(_same(value, v) for v in schema["enum"])
    if "anyOf" in schema:
        return any(admits(b, value) for b in schema["anyOf"])
    kind = schema.get("type")
    if kind == "object":
        props = schema["properties"]
        return isinstance(value, dict) and set(value) == set(props) and all(
            admits(props[k], value[k]) for k in props)
    if kind == "string":
        return isinstance(value, str) and schema.get("minLength", 0) <= len(value) \
            <= schema.get("maxLength", 10**9) and (
                "pattern" not in schema or re.search(schema["pattern"], value) is not None)
    if kind == "array":
        if not isinstance(value, list):
            return False
        if not schema.get("minItems", 0) <= len(value) <= schema.get("maxItems", 10**9):
            return False
        if "prefixItems" in schema:
            return len(value) == len(schema["prefixItems"]) and all(
                admits(s, v) for s, v in zip(schema["prefixItems"], value, strict=True))
        return all(admits(schema["items"], v) for v in value)
    raise ValueError(f"schema outside the supported subset: {schema!r}")


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    return a == b and type(a) is type(b) if not isinstance(a, list) else (
        isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b)))


__all__ = ["BUILDERS", "MIN_SAVING", "Schema", "admits", "answer_schema", "revision_ops",
           "subtask_schema", "suggested_handoffs"]
