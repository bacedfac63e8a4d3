"""Reading query type 1, hand-offs: an item goes over a counter, one chef giving, one taking."""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.clauses import Clause, doer_of, mention_list
from hrtml_plugins.llm_backends.rules.lexicon import PLURAL, SERVING, SPECIFIC_ACTIONS, station_word
from hrtml_plugins.llm_backends.rules.meaning import Intent, Understanding, plural_items
from hrtml_plugins.llm_backends.rules.places import VIA_RELS, Mention, counter_for
from hrtml_plugins.llm_backends.rules.scene import Scene, other

from hrtml_core.graph.subtask import ItemName, Role


def read_handoff(message: str, clauses: list[Clause], mentions: list[Mention], ctx: Scene,
                 forced: bool) -> Understanding | str | None:
    """1: an item goes through a counter, one chef putting it there and the other taking it."""
    giver: Role | None = None
    taker: Role | None = None
    where: list[Mention] = []
    items: list[ItemName] = []
    found = False
    for i, c in enumerate(clauses):
        places = mention_list(c, mentions)
        counters = [m for m in places if m.counter_like]
        passing = "pass" in c.actions or ("use" in c.actions and counters)
        putting = "put" in c.actions and counters
        if not (passing or putting):
            continue
        others = [o for j, o in enumerate(clauses) if j != i
                  and set(o.actions) & SPECIFIC_ACTIONS and doer_of(o) not in (None, doer_of(c))]
        one_off = (c.singular or c.urgent) and not c.habit and not others
        doer = doer_of(c)
        if passing:
            if c.subject == "we":
                giver, taker = None, None
            elif c.to_me or (doer == "robot" and not c.to_you):
                giver, taker = "robot", "human"
            else:
                giver = doer
                taker = other(doer) if doer else None
            if one_off and not counters and giver == "robot" and not forced:
                return None  # "hand me a dish": a one-off delivery, read as temporary
        else:
            if one_off and doer == "robot" and not forced:
                return None  # "put an onion on counter 7 now": temporary
            if not (others or c.plural or c.habit or c.to_me or c.to_you or c.pronoun
                    or doer == "human" or forced):
                return None
            giver = doer
            taker = doer_of(others[0]) if others else (
                "human" if c.to_me else "robot" if c.to_you else other(doer) if doer else None)
        where = counters
        via_station = [m for m in places if m.kind == "at" and m.relation in VIA_RELS]
        if via_station and not counters:
            what = plural_items(c.items) or "items"
            return (f"The {station_word(via_station[0].station)} is not a "
                    f"counter. Which counter should we use to pass the {what}?")
        items = list(c.items) or [it for o in others for it in o.items]
        found = True
        break
    if not found and forced:
        c = next((c for c in clauses if c.items), None)
        if c is None:
            return "Which item should we pass, and over which counter?"
        items = list(c.items)
        where = [m for m in mention_list(c, mentions) if m.counter_like]
        found = True
    if not found:
        return None
    if not items:
        items = _guess_handoff_item(clauses, mentions, ctx)
        if not items:
            return ("Which item should we pass: "
                    + " or ".join(PLURAL[i] for i in ctx.ingredients()) + " or dishes?")
    what = plural_items(items)
    counters: list[int] = []
    notes: list[str] = []
    for m in where:
        pid, note, problem = counter_for(m, ctx)
        if problem:
            return f"{problem}. Which counter should we use to pass the {what}?"
        if note:
            notes.append(note)
        if pid is not None and pid not in counters:
            counters.append(pid)
    near_human = any(m.kind == "nearme" for m in where)
    return Understanding(message=message, query_type=1, intent=Intent.HANDOFF,
                         items=items, giver=giver, taker=taker,
                         counter=counters[0] if counters else None, counters=counters,
                         notes=notes, near_human=near_human, actions=["pass"])


def _guess_handoff_item(clauses: list[Clause], mentions: list[Mention],
                        ctx: Scene) -> list[ItemName]:
    """ "Put it there and I'll take it to the pot": the item is the recipe's only ingredient."""
    ingredients = ctx.ingredients()
    to_window = any(m.station == SERVING for c in clauses for m in mention_list(c, mentions)) \
        or any(SERVING in c.stations for c in clauses)
    if to_window:
        return ["soup"]
    if len(ingredients) == 1:
        return ingredients  # type: ignore[return-value]
    return []
