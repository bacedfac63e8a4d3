"""Step 3 of reading a message: clauses, each with who does what with which items where.

The speaker "I" is the human, "you" the robot, an imperative is addressed to
the robot. Pronouns and bare subjects take the items of the clause before.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Literal

from hrtml_plugins.llm_backends.rules.lexicon import (
    ACTION_WORDS,
    DIRECTION_WORDS,
    INGREDIENT_WORDS,
    ITEM_WORDS,
    NEGATIONS,
    PLURAL_ITEM_WORDS,
    PRONOUNS,
    SINGULAR_MARKS,
    SPECIFIC_ACTIONS,
    STATION_TILES,
    ActionName,
    Station,
)
from hrtml_plugins.llm_backends.rules.places import TO_RELS, Mention
from hrtml_plugins.llm_backends.rules.scene import Scene

from hrtml_core.graph.subtask import ItemName, Role


@dataclass
class Clause:
    """One clause of the message: who does what with which items where."""

    tokens: list[str]
    subject: Role | Literal["we"] | None = None
    explicit: bool = False
    """The subject was named ("I", "you"); False for imperatives and "can you" requests."""
    negated: bool = False
    actions: list[ActionName] = field(default_factory=list)
    items: list[ItemName] = field(default_factory=list)
    plural: bool = False
    singular: bool = False
    stations: list[Station] = field(default_factory=list)
    places: list[int] = field(default_factory=list)
    to_me: bool = False
    to_you: bool = False
    urgent: bool = False
    habit: bool = False
    everything: bool = False
    rest: bool = False
    skill: bool = False
    pronoun: bool = False
    direction: str | None = None
    steps: int = 1
    ingredients: bool = False
    count: int | None = 1
    """"2 onions": 2; "fill the pot": None (as many as fit)."""

    @property
    def content(self) -> bool:
        """Whether the clause names any work at all."""
        return bool(self.items or set(self.actions) & SPECIFIC_ACTIONS or self.stations
                    or self.everything or self.rest or self.ingredients)


_SPLIT = re.compile(r"\s*(?:[,;.!?]|\band\b|\bbut\b|\bthen\b|\bwhile\b|\bso\b|\bplus\b"
                    r"|\balso\b|\bwhereas\b)\s*")
_SUBJECT_START = re.compile(r"^(?:(?:okay|please|and|so|then|now|maybe)\s+)*"
                            r"(i|you|we|canyou|let|robot|ihandle|youhandle|human)\b")


def read_clauses(text: str, mentions: list[Mention], ctx: Scene) -> list[Clause]:
    """Split into clauses at punctuation and conjunctions that start a new subject."""
    pieces = [p for p in _SPLIT.split(text) if p and p.strip()]
    merged: list[str] = []
    for piece in pieces:
        words = piece.split()
        own_subject = _SUBJECT_START.match(piece) or {"i", "ihandle", "youhandle"} & set(words)
        if merged and not own_subject:
            merged[-1] += " " + piece
        else:
            merged.append(piece)
    clauses = [_parse_clause(m.split(), mentions, ctx) for m in merged]
    # pronouns ("put them in the pot") and bare subjects take the items of the clause before
    for prev, cur in pairwise(clauses):
        if not cur.items and (cur.pronoun or not cur.content) and prev.items:
            cur.items = list(prev.items)
            cur.plural = cur.plural or prev.plural
    return [c for c in clauses if c.tokens]


def _parse_clause(tokens: list[str], mentions: list[Mention], ctx: Scene) -> Clause:
    c = Clause(tokens=tokens)
    verb_seen = False
    prev = ""
    for i, tok in enumerate(tokens):
        nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
        if tok.startswith("@"):
            c.places.append(int(tok[1:]))
        elif tok in ("i", "ihandle") and c.subject is None:
            c.subject, c.explicit = "human", True
        elif tok == "youhandle" and c.subject is None:
            c.subject, c.explicit = "robot", True
        elif tok == "canyou" and c.subject is None:
            c.subject, c.explicit = "robot", False
        elif tok == "you":
            if verb_seen or prev in ("to", "for", "with", "give", "pass", "hand", "bring",
                                     "send", "show", "tell", "let", "help", "than"):
                c.to_you = True
            elif c.subject is None:
                c.subject, c.explicit = "robot", True
        elif tok in ("we", "us", "someone", "somebody", "anyone", "anybody", "who", "both") \
                and c.subject is None and not verb_seen:
            c.subject, c.explicit = "we", True
        elif tok in ("robot", "bot") and c.subject is None and not verb_seen:
            c.subject, c.explicit = "robot", True
        elif tok == "human" and c.subject is None and not verb_seen:
            c.subject, c.explicit = "human", True
        elif tok == "me":
            c.to_me = True
        elif tok in ITEM_WORDS:
            c.items.append(ITEM_WORDS[tok])
            if prev.isdigit() and prev != "1":
                c.count = max(1, min(int(prev), 3))
            if tok in PLURAL_ITEM_WORDS:
                c.plural = True
            elif prev in SINGULAR_MARKS or prev.isdigit() and prev == "1":
                c.singular = True
        elif tok in INGREDIENT_WORDS:
            c.ingredients = True
            c.plural = c.plural or tok.endswith("s")
        elif tok in STATION_TILES and tok not in ITEM_WORDS:
            c.stations.append(STATION_TILES[tok])
        elif tok in ACTION_WORDS:
            action = ACTION_WORDS[tok]
            if tok == "skilled":
                c.skill = True
            if tok in ("fill", "filling"):
                c.count = None
            if tok == "take" and ("to" in tokens[i + 1:] or any(
                    t.startswith("@") and mentions[int(t[1:])].relation in TO_RELS
                    for t in tokens[i + 1:])):
                action = "bring"
            if tok == "start" and nxt in ("with", "by", "from"):
                action = "do"
            if tok == "leave" and not any(t.startswith("@") or t in ("it", "them")
                                          for t in tokens[i + 1:]):
                action = "do"
            if tok in ("like", "love", "enjoy") and c.subject is None:
                continue
            if action not in c.actions:
                c.actions.append(action)
            if action not in ("do", "wait"):
                verb_seen = True
        elif tok == "makeway":
            c.actions = [a for a in c.actions if a != "get"] + ["move"]
            verb_seen = True
        elif tok in NEGATIONS:
            c.negated = True
        elif tok in PRONOUNS:
            c.pronoun = True
        elif tok == "now" or tok == "first":
            c.urgent = True
        elif tok in ("always", "keep", "continue", "every", "each"):
            c.habit = True
        elif tok == "everything" or tok == "all" and not (set(tokens[i + 1:i + 3]) & set(ITEM_WORDS)):
            c.everything = True
        elif tok == "therest":
            c.rest = True
        elif tok in DIRECTION_WORDS and c.direction is None:
            c.direction = DIRECTION_WORDS[tok]
        elif tok.isdigit() and nxt.startswith(("step", "cell", "square", "tile", "space")) or tok.isdigit() and c.direction is not None and prev in DIRECTION_WORDS:
            c.steps = max(1, min(int(tok), 10))
        prev = tok
    if "move" in c.actions and (c.items or c.ingredients) and not c.direction:
        c.actions = [a for a in c.actions if a != "move"] + ["bring"]
    if "move" in c.actions and set(c.actions) & (SPECIFIC_ACTIONS | {"pass"}):
        c.actions.remove("move")  # "go get an onion": the going is part of the getting
    if "wait" in c.actions and (c.places or c.stations) and not c.items:
        c.actions = [a if a != "wait" else "move" for a in c.actions]  # "stay near the pot"
    if "wait" in c.actions and (set(c.actions) - {"wait", "do"} or c.items):
        c.actions.remove("wait")  # "stop taking onions" is about the onions
        if {"stop", "quit", "freeze"} & set(tokens):
            c.negated = True
    if c.ingredients:
        c.items += [i for i in ctx.ingredients() if i not in c.items]  # type: ignore[misc]
    c.items = list(dict.fromkeys(c.items))
    if c.count != 1 and not c.habit:
        c.plural = False  # "put 2 onions in the pot": a quantity, not "onions in general"
    if c.plural:
        c.singular = False
    return c


def mention_list(c: Clause, mentions: list[Mention]) -> list[Mention]:
    return [mentions[i] for i in c.places]


def doer_of(c: Clause) -> Role | None:
    """Who does the clause's work: its subject, the robot for an imperative or request."""
    if c.subject in ("robot", "human"):
        return c.subject  # type: ignore[return-value]
    if c.subject is None:
        return "robot"
    return None
