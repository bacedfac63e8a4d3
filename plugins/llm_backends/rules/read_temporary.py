"""Reading query type 3, one-off requests: "bring me a dish", "start the pot now", "put it down"."""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.clauses import Clause, doer_of, mention_list
from hrtml_plugins.llm_backends.rules.lexicon import ARTICLE, POT, SERVING, SPECIFIC_ACTIONS
from hrtml_plugins.llm_backends.rules.meaning import Intent, Understanding
from hrtml_plugins.llm_backends.rules.places import Mention, counter_for, station_positions
from hrtml_plugins.llm_backends.rules.scene import Scene

from hrtml_core.graph.subtask import ItemName
from hrtml_core.kitchen.layout import Tile


def read_temporary(message: str, clauses: list[Clause], mentions: list[Mention], ctx: Scene,
                   forced: bool) -> Understanding | str | None:
    """3: a one-off request to the robot ("bring me a dish", "start the pot now")."""
    for c in clauses:
        doer = doer_of(c)
        if doer != "robot" or c.negated:
            continue
        bring = "bring" in c.actions and not c.habit
        one_off = c.urgent or forced or bring or (not c.explicit and not c.habit
                                                  and not c.plural and not c.everything
                                                  and not c.rest)
        if not one_off:
            continue
        found = _temporary_from(message, c, mention_list(c, mentions), ctx, forced)
        if found is not None:
            return found
    return None


def _temporary_from(message: str, c: Clause, places: list[Mention],
                    ctx: Scene, forced: bool = False) -> Understanding | str | None:
    acts = set(c.actions)
    stations = [m for m in places if m.station_like and not m.error]
    counters = [m for m in places if m.counter_like]
    errors = [m for m in places if m.error]
    pots = _pots_named(stations, c, ctx)
    entities = {"who": "robot", "actions": list(c.actions), "items": list(c.items)}
    if "cook" in acts:
        if errors:
            return f"{errors[0].error}. Which pot should I start?"
        return Understanding(message=message, query_type=3, intent=Intent.COOK,
                             targets=pots, **entities)
    if acts & {"serve", "plate"} or ("put" in acts and "soup" in c.items and
                                     any(m.station == SERVING for m in stations)):
        return Understanding(message=message, query_type=3, intent=Intent.SERVE, **entities)
    wants_delivery = "bring" in acts or bool(acts & {"get", "pass"} and c.to_me)
    if wants_delivery:
        return _delivery_request(message, c, counters, errors, ctx, entities)
    if "put" in acts:
        return _put_request(message, c, pots, counters, errors, ctx, entities)
    if "get" in acts:
        item = _one_item(c, ctx)
        if item is None:
            return "What should I pick up: " + ", ".join(ctx.ingredients()) + " or a dish?"
        entities["items"] = [item]
        if item == "soup":
            return Understanding(message=message, query_type=3, intent=Intent.SERVE, **entities)
        return Understanding(message=message, query_type=3, intent=Intent.FETCH, **entities)
    item = _one_item(c, ctx)
    if item is not None and not acts & SPECIFIC_ACTIONS and (c.urgent or forced):
        # "onions, now": the next step of that item for the plan
        entities["items"] = [item]
        if item in ("onion", "tomato"):
            return Understanding(message=message, query_type=3, intent=Intent.FILL_POT,
                                 targets=pots, **entities)
        if item == "dish":
            return Understanding(message=message, query_type=3, intent=Intent.BRING,
                                 near_human=True, **entities)
        return Understanding(message=message, query_type=3, intent=Intent.SERVE, **entities)
    return None


def _delivery_request(message: str, c: Clause, counters: list[Mention],
                      errors: list[Mention], ctx: Scene, entities: dict) -> Understanding | str:
    """ "Bring me a dish (on counter 7)": get the item, leave it on a counter for the human."""
    item = _one_item(c, ctx)
    if item is None:
        return ("What should I bring you: "
                + ", ".join(ARTICLE[i] for i in ctx.ingredients()) + " or a dish?")
    if errors:
        return f"{errors[0].error}. Where should I put the {item}?"
    counter, notes = _first_counter(counters, ctx)
    if isinstance(notes, str):
        return notes
    entities["items"] = [item]
    near_human = not counters or any(m.kind == "nearme" for m in counters)
    return Understanding(message=message, query_type=3, intent=Intent.BRING, counter=counter,
                         notes=notes, near_human=near_human, count=c.count or 1, **entities)


def _put_request(message: str, c: Clause, pots: list[int], counters: list[Mention],
                 errors: list[Mention], ctx: Scene, entities: dict) -> Understanding | str:
    """ "Put an onion in the pot", "put it down", "put a dish on counter 7"."""
    item = _one_item(c, ctx)
    into_pot = bool(pots) or POT in c.stations
    down = "drop" in c.tokens  # "put it down", "drop that"
    if errors:
        return f"{errors[0].error}. Where should I put {'the ' + item if item else 'it'}?"
    if into_pot or (item in ("onion", "tomato") and not counters and not down):
        if item is None:
            item = _ingredient_for_pot(c, ctx, into_pot)
            if item is None:
                return ("Which ingredient should I put in the pot: "
                        + " or ".join(ctx.ingredients()) + "?")
        entities["items"] = [item]
        if item not in ("onion", "tomato"):  # "put the dish in the pot": plate and serve
            return Understanding(message=message, query_type=3, intent=Intent.SERVE,
                                 **entities)
        return Understanding(message=message, query_type=3, intent=Intent.FILL_POT,
                             targets=pots, count=c.count, **entities)
    counter, notes = _first_counter(counters, ctx)
    if isinstance(notes, str):
        return notes
    if item is None or down:
        return Understanding(message=message, query_type=3, intent=Intent.DROP,
                             counter=counter, notes=notes, **entities)
    return _delivery_request(message, c, counters, errors, ctx, entities)


def _ingredient_for_pot(c: Clause, ctx: Scene, into_pot: bool) -> ItemName | None:
    """ "Put it in the pot": what the robot holds, or the recipe's only ingredient."""
    held = ctx.held("robot")
    if held in ("onion", "tomato"):
        return held  # type: ignore[return-value]
    if len(ctx.ingredients()) == 1 and (into_pot or c.pronoun):
        return ctx.ingredients()[0]  # type: ignore[return-value]
    return None


def _first_counter(counters: list[Mention], ctx: Scene) -> tuple[int | None, list[str] | str]:
    """The first counter mention resolved: (id or None, notes), or a question (str)."""
    for m in counters:
        pid, note, problem = counter_for(m, ctx)
        if problem:
            return None, f"{problem}. Which counter should I use?"
        if pid is not None:
            return pid, [note] if note else []
    return None, []


def _pots_named(stations: list[Mention], c: Clause, ctx: Scene) -> list[int]:
    pots: list[int] = []
    for m in stations:
        if m.pid is not None and m.tile is not None and m.tile.is_pot:
            pots.append(m.pid)
        elif m.station and Tile.POT in m.station:
            pots += station_positions(ctx.layout, POT, m.side)
    return list(dict.fromkeys(pots))


def _one_item(c: Clause, ctx: Scene) -> ItemName | None:
    if c.items:
        return c.items[0]
    return None
