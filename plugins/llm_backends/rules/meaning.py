"""What a message means: the `Understanding` the readers build and `revise` acts on.

Also the work an `Assignment` names, in words (`describe_work`) and as a
test on a subtask (`matches`), which reading and revising both need.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Literal

from hrtml_plugins.llm_backends.rules.lexicon import (
    DISHES,
    DISPENSERS,
    ONIONS,
    PLURAL,
    POT,
    SERVING,
    SPECIFIC_ACTIONS,
    TOMATOES,
    ActionName,
    Station,
)
from pydantic import BaseModel, Field

from hrtml_core.graph.subtask import ItemName, Role, TaskType
from hrtml_core.kitchen.layout import Cell, Tile

QueryType = Literal[0, 1, 2, 3]


class Intent(StrEnum):
    """The finer reading behind a query type (what `revise` builds)."""

    UNCLEAR = "unclear"
    NEXT_STEP = "next_step"
    """0: the human asks what to do; answered with their next step, nothing asked back."""
    PREFERENCE = "preference"
    """2: who should do which subtasks."""
    HANDOFF = "handoff"
    """1: route an item through a counter, one chef giving, the other taking."""
    MAKE_WAY = "make_way"
    """3: the robot steps out of the human's way."""
    MOVE = "move"
    """3: the robot walks to a named cell."""
    BRING = "bring"
    """3: the robot gets an item and puts it on a counter (near the human by default)."""
    FETCH = "fetch"
    """3: the robot picks an item up."""
    FILL_POT = "fill_pot"
    """3: the robot gets an ingredient and puts it in a pot."""
    COOK = "cook"
    """3: the robot starts a pot."""
    SERVE = "serve"
    """3: the robot plates (if needed) and serves a soup."""
    DROP = "drop"
    """3: the robot puts down what it holds."""


INTENT_TYPE: dict[Intent, QueryType] = {
    Intent.UNCLEAR: 0, Intent.HANDOFF: 1, Intent.PREFERENCE: 2,
    Intent.MAKE_WAY: 3, Intent.MOVE: 3, Intent.BRING: 3, Intent.FETCH: 3,
    Intent.FILL_POT: 3, Intent.COOK: 3, Intent.SERVE: 3, Intent.DROP: 3,
}


class Assignment(BaseModel):
    """One "who does what" of a preference: `who` should do the matching subtasks."""

    who: Role
    items: list[ItemName] = Field(default_factory=list)
    actions: list[ActionName] = Field(default_factory=list)
    stations: list[Station] = Field(default_factory=list,
                                    description="Tile kinds named without an item (a pot, ...).")
    everything: bool = False
    rest: bool = False
    """"you do the rest": every subtask nobody prefers yet."""
    skill: bool = False
    """"I am good at ...": the notes say so instead of "prefers"."""
    counters: bool = False
    """The clause named a counter: hand-off nodes on counters match too."""

    def describe(self) -> str:
        """A short verb phrase: "get onions", "cook", "handle dishes"."""
        return describe_work(self.items, self.actions, self.stations, self.everything,
                             self.rest)


class Understanding(BaseModel):
    """What one message means: the query type, the intent and its entities."""

    message: str
    query_type: QueryType
    intent: Intent = Intent.UNCLEAR
    question: str = Field(default="", max_length=200)
    """For query type 0: what to ask the human."""
    items: list[ItemName] = Field(default_factory=list)
    actions: list[ActionName] = Field(default_factory=list)
    who: Role | None = None
    """Who the message is about doing the work (the first clause's subject)."""
    assignments: list[Assignment] = Field(default_factory=list)
    giver: Role | None = None
    taker: Role | None = None
    counter: int | None = None
    """A counter position id the human named (a hand-off or where to put an item)."""
    counters: list[int] = Field(default_factory=list)
    """Every counter named, in order: with one per item, item k goes over counter k."""
    count: int | None = 1
    """How many of the item a temporary request is for (None: "fill the pot", as many as fit)."""
    targets: list[int] = Field(default_factory=list)
    """Station position ids the human named (which pot to fill or start)."""
    positions: list[int] = Field(default_factory=list)
    """Every position id the message named or described ("the counter by the pot"), resolved."""
    cell: Cell | None = None
    """The floor cell of a move."""
    near_human: bool = False
    """The human said "here" / "near me": counters near the human are meant."""
    notes: list[str] = Field(default_factory=list)
    """How places were read (said back to the human in the reply)."""


def describe_work(items: list[str], actions: list[str], stations: list[Station] = (),
                  everything: bool = False, rest: bool = False) -> str:
    """A short phrase for the work meant: "get onions", "cook", "serve", "handle dishes"."""
    if everything:
        return "do everything"
    if rest:
        return "do the rest"
    acts = [a for a in actions if a in SPECIFIC_ACTIONS]
    item_acts = [a for a in acts if a in ("get", "put", "bring")]
    other = [a for a in ("cook", "plate", "serve") if a in acts]
    redundant = ({"soup"} if {"serve", "plate"} & set(other) else set()) | \
        ({"onion", "tomato"} if "cook" in other else set())
    parts: list[str] = []
    if item_acts:
        verbs = " and ".join({"get": "get", "put": "put", "bring": "carry"}[a] for a in item_acts)
        what = plural_items(items) or "things"
        into_pot = item_acts == ["put"] and items and set(items) <= {"onion", "tomato"}
        parts.append(f"{verbs} {what}" + (" in the pot" if into_pot else ""))
    elif [i for i in items if i not in redundant]:
        parts.append("take care of the " + plural_items([i for i in items
                                                         if i not in redundant]))
    parts += [{"cook": "cook", "plate": "plate the soup", "serve": "serve"}[a] for a in other]
    if parts:
        return " and ".join(parts)
    return "take care of " + " and ".join(
        _STATION_WORK.get(s) or " and ".join(f"the {t.kind}" for t in s)
        for s in dict.fromkeys(stations))


_STATION_WORK: dict[Station, str] = {
    POT: "the pot", SERVING: "serving", DISHES: "the dishes", ONIONS: "the onions",
    TOMATOES: "the tomatoes", DISPENSERS: "the dispensers",
}
"""What taking care of a station is, in words."""


def plural_items(items: list[str]) -> str:
    return " and ".join(PLURAL.get(i, i) for i in items)


def matches(a: Assignment, task_type: TaskType, item: str | None, tiles: set[Tile]) -> bool:
    """Whether a subtask of this type, item and target tiles is what the assignment means.

    Items pick the subtasks of that item (dishes also the plating, which needs a
    dish in hand); actions narrow to getting / putting / cooking / serving /
    plating; stations without items pick the subtasks at that station.
    """
    if a.everything or a.rest:
        return True
    acts = set(a.actions) & SPECIFIC_ACTIONS
    items = set(a.items)
    if not acts and not items:
        if not a.stations:
            return False
        return any(set(s) & tiles for s in a.stations)
    item_acts = acts & {"get", "put", "bring"}
    other_acts = acts - item_acts
    # "serving soup", "cook the onions": the item only names what the action works on
    redundant = ({"soup"} if other_acts & {"serve", "plate"} else set()) | \
        ({"onion", "tomato"} if "cook" in other_acts else set())
    ok = False
    if "cook" in other_acts:
        ok |= task_type == TaskType.OPERATING
    if "serve" in other_acts:
        ok |= task_type == TaskType.PUTTING and item == "soup" \
            and any(t.is_serving for t in tiles)
    if "plate" in other_acts:
        ok |= task_type == TaskType.GETTING and item == "soup"
    if item_acts:
        item_ok = not items or item in items
        real = bool(items) or item != "soup"  # "I'll pick things up": not the plating
        if "get" in item_acts:
            ok |= task_type == TaskType.GETTING and item_ok and real
        if "put" in item_acts:
            ok |= task_type == TaskType.PUTTING and item_ok and real
        if "bring" in item_acts:  # carrying a dish to the pot is plating
            ok |= task_type in (TaskType.GETTING, TaskType.PUTTING) and item_ok
            ok |= "dish" in items and task_type == TaskType.GETTING and item == "soup"
    elif items - redundant:
        free = items - redundant
        ok |= item in free or ("dish" in free and task_type == TaskType.GETTING
                               and item == "soup")
    return ok
