"""What a human chat message means, without a language model.

This is the "ear" of the model-free `rules` backend: the robot people meet
when no API key is set. It turns one chat message into an `Understanding`:
HRT-ML's query type (1 change the plan's structure, 2 state a preference,
3 ask for a temporary subtask, 0 unsure) plus the entities the graph revision
needs (items, actions, who, position ids, a floor cell).

It works in small explicit steps, each a table or a short function, so a
phrasing that goes wrong can be traced and fixed by adding a row:

1. `normalize` (normalize.py): lowercase, expand contractions and chat slang,
   fix small typos, fold multi-word phrases into single tokens.
2. `extract_places` (places.py): replace place phrases with ``@k``.
3. `read_clauses` (clauses.py): split the message into clauses, each with a
   subject, its actions, items and places.
4. `_decide` (here): pick the query type from the clauses, most specific
   first, with one reader per kind (read_move.py, read_handoff.py,
   read_temporary.py, read_preference.py); anything else is 0 with a
   clarifying question that names what was missing.

What needs the subtask graph (the hand-off counter with the cheapest route
when none was named, where to step aside to) is left to `revise`.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from hrtml_plugins.llm_backends.rules.clauses import Clause, read_clauses
from hrtml_plugins.llm_backends.rules.conflicts import conflict_question
from hrtml_plugins.llm_backends.rules.lexicon import (
    FILLER_WORDS,
    GREETINGS,
    PLURAL,
    TYPE_ANSWERS,
    WH_WORDS,
    WHO_ANSWERS,
    ActionName,
)
from hrtml_plugins.llm_backends.rules.meaning import Intent, Understanding, describe_work
from hrtml_plugins.llm_backends.rules.next_step import NO_PLAN, asks_for_help, next_step_answer
from hrtml_plugins.llm_backends.rules.normalize import apply_corrections, normalize
from hrtml_plugins.llm_backends.rules.places import Mention, extract_places, resolve
from hrtml_plugins.llm_backends.rules.read_handoff import read_handoff
from hrtml_plugins.llm_backends.rules.read_move import read_move
from hrtml_plugins.llm_backends.rules.read_preference import read_preference
from hrtml_plugins.llm_backends.rules.read_temporary import read_temporary
from hrtml_plugins.llm_backends.rules.scene import Scene

from hrtml_core.graph.subtask import ItemName, Role
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.state import KitchenState
from hrtml_core.planning.costs import cost_table
from hrtml_core.reasoning.requests import Classification

if TYPE_CHECKING:
    from hrtml_core.reasoning.requests import Situation


GENERIC_QUESTION = ("Do you want me to change who does what, or should I do something "
                    "right now?")

_SUGGESTIONS = re.compile(r"^(how about|what about|what if|why not|maybe|perhaps|i think|"
                          r"i suggest|suggestion|idea)\b\s*")


def understand(message: str, layout: Layout, state: KitchenState | None = None,
               robot: int | None = None, previous: str | None = None,
               query_type: int | None = None) -> Understanding:
    """Read one chat message from the human.

    `previous` is the earlier message the robot asked about: an answer like
    "1", "preference", "do it now", "me" or "counter 7" then settles that
    message. `query_type`, when given, forces the type (an LLM or an earlier
    answer already classified the message) and only the entities are read.
    """
    ctx = Scene(layout, state, layout.robot if robot is None else robot, cost_table(layout))
    if previous:
        answered = _answer_to_question(message, previous, ctx)
        if answered is not None:
            return answered
    result = _understand(message, ctx, forced=query_type)
    if previous and result.query_type == 0 and result.intent != Intent.NEXT_STEP:
        # classified together, revised together
        for earlier in (_filled_in(previous, message, ctx), f"{previous}, {message}"):
            if earlier is None:
                continue
            combined = _understand(earlier, ctx, forced=query_type)
            if combined.query_type != 0:
                return combined
    return result


def _filled_in(previous: str, answer: str, ctx: Scene) -> str | None:
    """The earlier message with its one unusable place replaced by the answer's place.

    "put onion on counter 9999" asked "Where should I put the onion?"; the answer
    "counter 10" makes it "put onion on counter 10". None when that does not fit.
    """
    before, bad = _places(previous, ctx)
    _, good = _places(answer, ctx)
    wrong = [m for m in bad if m.error]
    usable = [m for m in good if not m.error]
    if len(wrong) != 1 or len(usable) != 1:
        return None
    return before.replace(wrong[0].text, usable[0].text, 1)


def _places(message: str, ctx: Scene) -> tuple[str, list[Mention]]:
    text = apply_corrections(normalize(message))
    _, mentions = extract_places(text)
    for m in mentions:
        resolve(m, ctx)
    return text, mentions


def classify(message: str, situation: Situation, previous: str | None = None) -> Classification:
    """HRT-ML's query type of a message (0 with a clarifying question when unsure).

    `previous` is the earlier unclear message when this one answers the robot's
    question; without it, it is taken from `situation.history` (see
    `previous_unclear`). `situation.query_type` is not used: this decides it.
    """
    if previous is None:
        previous = previous_unclear(situation.history, message)
    u = understand(message, situation.layout, situation.state, situation.robot,
                   previous=previous)
    return Classification(query_type=u.query_type, question=answer_of(u, situation))


def answer_of(u: Understanding, situation: Situation) -> str:
    """What the robot says to a message of type 0: its question, or the next step asked for."""
    return next_step_answer(situation) if u.intent == Intent.NEXT_STEP else u.question


def previous_unclear(history: list[str], message: str = "") -> str | None:
    """The human message the robot last asked about, if the robot's last line was a question.

    History lines may carry a speaker prefix ("human: ...", "robot: ..."); without
    prefixes they are taken to alternate, the last one the robot's. A last line
    equal to `message` is the message itself and is skipped.
    """
    lines = [h.strip() for h in history if h and h.strip()]
    if lines and _strip_speaker(lines[-1])[1] == message.strip():
        lines = lines[:-1]
    if len(lines) < 2:
        return None
    speaker, last = _strip_speaker(lines[-1])
    if speaker == "human" or not last.endswith("?"):
        return None
    for line in reversed(lines[:-1]):
        who, text = _strip_speaker(line)
        if who in ("human", None):
            return text
    return None


def _strip_speaker(line: str) -> tuple[str | None, str]:
    m = re.match(r"^\s*(human|user|you|me|player|robot|assistant|ai|bot|chef)\s*:\s*(.*)$",
                 line, re.IGNORECASE | re.DOTALL)
    if not m:
        return None, line.strip()
    who = m.group(1).lower()
    return ("human" if who in ("human", "user", "you", "me", "player") else "robot",
            m.group(2).strip())


def _answer_to_question(message: str, previous: str, ctx: Scene) -> Understanding | None:
    """A short answer to "which type?" or "who?": apply it to the earlier message."""
    text = normalize(message)
    words = [w for w in re.findall(r"[a-z0-9]+", text) if w not in FILLER_WORDS or w == "i"]
    short = " ".join(words)
    for qtype, answers in TYPE_ANSWERS.items():
        if short in answers or text.strip(" .!?") in answers:
            return _understand(previous, ctx, forced=qtype)
    who = WHO_ANSWERS.get(short) or WHO_ANSWERS.get(text.strip(" .!?"))
    if who is not None:
        return _understand(previous, ctx, forced=None, who=who)
    return None


def _understand(message: str, ctx: Scene, forced: int | None,
                who: Role | None = None) -> Understanding:
    text = apply_corrections(normalize(message))
    text = _SUGGESTIONS.sub("", text)
    text, mentions = extract_places(text)
    for m in mentions:
        resolve(m, ctx)
    clauses = read_clauses(text, mentions, ctx)
    if who is not None:
        for c in clauses:
            if c.subject in (None, "we"):
                c.subject, c.explicit = who, True
    u = _decide(message, text, clauses, mentions, ctx, forced)
    named = [m.pid for m in mentions if m.pid is not None and not m.error]
    resolved = u.counters + ([u.counter] if u.counter is not None else []) + u.targets
    u.positions = list(dict.fromkeys(named + resolved))
    return u


def _unclear(message: str, question: str, **entities) -> Understanding:
    return Understanding(message=message, query_type=0, intent=Intent.UNCLEAR,
                         question=question[:200], **entities)


def _all_items(clauses: list[Clause]) -> list[ItemName]:
    return list(dict.fromkeys(i for c in clauses for i in c.items))


def _all_actions(clauses: list[Clause]) -> list[ActionName]:
    return list(dict.fromkeys(a for c in clauses for a in c.actions))


def _decide(message: str, text: str, clauses: list[Clause], mentions: list[Mention],
            ctx: Scene, forced: int | None) -> Understanding:
    """Choose the query type and collect its entities (see the module docstring)."""
    base = {"items": _all_items(clauses), "actions": _all_actions(clauses),
            "who": next((c.subject for c in clauses if c.subject in ("robot", "human")), None)}
    tokens = text.split()
    if not tokens:
        return _unclear(message, "I didn't catch that. " + GENERIC_QUESTION, **base)
    if forced is None and asks_for_help(text):
        return Understanding(message=message, query_type=0, intent=Intent.NEXT_STEP,
                             question=NO_PLAN, **base)
    if forced is None:
        early = _smalltalk(message, text, tokens, clauses) or \
            conflict_question(tokens, clauses, mentions)
        if early is not None:
            return _unclear(message, early, **base)
    readers = {
        1: [read_handoff],
        2: [read_preference],
        3: [read_move, read_temporary],
    }
    order = readers.get(forced, [read_move, read_handoff, read_temporary,  # type: ignore[arg-type]
                                 read_preference])
    for reader in order:
        found = reader(message, clauses, mentions, ctx, forced is not None)
        if isinstance(found, Understanding):
            for key, value in base.items():
                if not getattr(found, key):
                    setattr(found, key, value)
            if forced is not None and found.query_type != 0:
                found.query_type = forced  # type: ignore[assignment]
            return found
        if isinstance(found, str):
            return _unclear(message, found, **base)
    return _unclear(message, _missing_question(clauses, ctx, forced), **base)


def _smalltalk(message: str, text: str, tokens: list[str],
               clauses: list[Clause]) -> str | None:
    """A question for greetings, thanks and questions that ask for no change."""
    words = [t for t in tokens if not t.startswith("@") and t not in ",.;!?"]
    content = any(c.content or "move" in c.actions or "pass" in c.actions for c in clauses)
    if words in (["commands"], ["what", "can", "you", "do"], ["what", "canyou", "do"],
                 ["how", "does", "this", "work"]):  # "can you": one token
        return ("I can change who does what (\"I'll get the onions\"), pass things over a "
                "counter (\"pass me onions over counter 7\") or act now (\"bring me a dish\").")
    if all(w in GREETINGS for w in words) and not content:
        if any(w in ("thanks", "thank", "cheers") for w in words):
            return ("You're welcome! Anything to change: who does what, or something I should "
                    "do right now?")
        if any(w in ("hi", "hello", "hey", "yo", "hiya", "howdy", "greetings", "morning")
               for w in words):
            return ("Hi! Do you want to change who does what (say \"I'll get the onions\"), "
                    "or should I do something right now (say \"move out of my way\")?")
        return "Okay! " + GENERIC_QUESTION
    first = words[0] if words else ""
    asks = message.strip().endswith("?") or first in WH_WORDS
    if asks and (first in WH_WORDS or first in ("should", "do", "does", "is", "are", "am",
                                                   "shall", "did")):
        return ("I can't answer questions yet, only act on plans. " + GENERIC_QUESTION)
    return None


def _missing_question(clauses: list[Clause], ctx: Scene, forced: int | None) -> str:
    """The clarifying question when no reader found enough: say what was missing."""
    items = _all_items(clauses)
    actions = set(_all_actions(clauses))
    if "wait" in actions:
        return ("I can't hold still on request yet. Should I move out of your way, or go to a "
                "cell like (3, 2)?")
    if any(c.subject == "we" and c.content for c in clauses):
        return f"Who should {describe_work(items, list(actions))}: you or me?"
    if forced == 2 or any(c.subject in ("robot", "human") and c.explicit for c in clauses):
        return "Which tasks do you mean: " + _task_menu(ctx) + "?"
    if items:
        what = describe_work(items, list(actions))
        return f"Do you want to change who will {what}, or should I do it right now?"
    if forced == 3:
        return ("What should I do right now: move out of your way, bring you a dish, or start "
                "the pot?")
    return GENERIC_QUESTION


def _task_menu(ctx: Scene) -> str:
    return ", ".join([PLURAL[i] for i in ctx.ingredients()] + ["dishes", "cooking"]) + \
        " or serving"
