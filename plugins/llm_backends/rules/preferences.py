"""Revising for query type 2, preferences: who should do which open subtasks.

`SetNotes` with `preferred` on every open subtask an assignment names, the
notes saying why ("human prefers to get onions").
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.meaning import Assignment, Understanding, matches
from hrtml_plugins.llm_backends.rules.work import Work, is_open

from hrtml_core.graph.revisions import SetNotes
from hrtml_core.graph.subtask import Subtask


def preference(u: Understanding, w: Work) -> str:
    """SetNotes + preferred on the open subtasks each assignment names."""
    claimed: set[int] = set()
    said: list[str] = []
    missing: list[str] = []
    ordered = sorted(u.assignments, key=lambda a: a.rest)  # "the rest" after the others
    for a in ordered:
        ids = [s.id for s in w.graph.subtasks if is_open(s) and _wanted(a, s, w)
               and not (a.rest and (s.id in claimed or s.preferred is not None))]
        if not ids:
            missing.append(a.describe())
            continue
        claimed.update(ids)
        verb = "is good at" if a.skill else "prefers to"
        what = a.describe()
        if a.skill:
            what = _gerund(what)
        w.revisions.append(SetNotes(ids=ids, notes=f"{a.who} {verb} {what}"[:200],
                                    preferred=a.who))
        said.append(("you'll " if a.who == "human" else "I'll ") + a.describe())
    if not said:
        return (f"This plan has nothing left to {missing[0]}, so I changed nothing."
                if missing else "I found nothing to change.")
    reply = "Okay: " + " and ".join(said) + "."
    if missing:
        reply += f" (Nothing left to {missing[0]}.)"
    return reply


def _wanted(a: Assignment, s: Subtask, w: Work) -> bool:
    if w.on_counters(s) and not (a.counters or a.everything or a.rest):
        return False  # hand-off nodes on counters only when a counter was named
    return matches(a, s.task_type, s.item, w.tiles(s))


def _gerund(phrase: str) -> str:
    words = phrase.split(" ", 1)
    verb = {"get": "getting", "put": "putting", "cook": "cooking", "serve": "serving",
            "carry": "carrying", "plate": "plating", "handle": "handling", "do": "doing"}
    return " ".join([verb.get(words[0], words[0])] + words[1:])
