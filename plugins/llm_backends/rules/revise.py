"""Graph revisions for what the human said, without a language model.

`revise` turns an `Understanding` (see `understand.py`) into the revisions
HRT-ML's Coordinator makes for each query type, plus one short sentence back.
One module builds each kind: preferences.py (2, `SetNotes` with `preferred`),
handoffs.py (1, `InsertHandoff`), moves.py and temporary.py (3,
`AddEmergency` nodes for the robot).

Every answer is checked by applying it to a copy of the graph; an answer that
would not apply is replaced by an apology with no revisions, so the caller
never receives a revision the graph refuses.
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.handoffs import handoff
from hrtml_plugins.llm_backends.rules.meaning import Intent, Understanding
from hrtml_plugins.llm_backends.rules.moves import make_way, move
from hrtml_plugins.llm_backends.rules.preferences import preference
from hrtml_plugins.llm_backends.rules.temporary import bring, cook, drop, fetch, fill_pot, serve
from hrtml_plugins.llm_backends.rules.understand import answer_of, previous_unclear, understand
from hrtml_plugins.llm_backends.rules.work import Work

from hrtml_core.graph.graph import GraphError
from hrtml_core.reasoning.requests import RevisionAnswer, Situation

__all__ = ["revise", "revise_message"]

_MAX_REVISIONS = 12


def revise_message(situation: Situation, previous: str | None = None) -> RevisionAnswer:
    """Understand `situation.message` and revise `situation.graph` for it.

    `situation.query_type`, when set (the Coordinator classified the message
    already, maybe with another backend), fixes the type. `previous` is the
    earlier unclear message; by default it comes from `situation.history`.
    """
    if previous is None:
        previous = previous_unclear(situation.history, situation.message)
    u = understand(situation.message, situation.layout, situation.state, situation.robot,
                   previous=previous, query_type=situation.query_type)
    return revise(u, situation)


def revise(u: Understanding, situation: Situation) -> RevisionAnswer:
    """The revisions for `situation.graph` and one short sentence back to the human."""
    if u.query_type == 0:
        return RevisionAnswer(reply=(answer_of(u, situation) or
                                     "Could you say that another way?")[:200],
                              revisions=[])
    graph = situation.graph
    if graph is None:
        return RevisionAnswer(reply="I have no plan to change yet.", revisions=[])
    builders = {
        Intent.PREFERENCE: preference, Intent.HANDOFF: handoff, Intent.MAKE_WAY: make_way,
        Intent.MOVE: move, Intent.BRING: bring, Intent.FETCH: fetch,
        Intent.FILL_POT: fill_pot, Intent.COOK: cook, Intent.SERVE: serve,
        Intent.DROP: drop,
    }
    build = builders.get(u.intent)
    if build is None:
        return RevisionAnswer(reply="Could you say that another way?", revisions=[])
    w = Work(situation, graph)
    reply = build(u, w)
    if u.notes and w.revisions:
        reply = _sentence("; ".join(u.notes)) + " " + reply
    revisions = w.revisions[:_MAX_REVISIONS]
    try:
        graph.copy().apply(revisions)
    except GraphError as err:
        return RevisionAnswer(reply=f"Sorry, I couldn't change the plan: {err}"[:200],
                              revisions=[])
    return RevisionAnswer(reply=reply[:200], revisions=revisions)


def _sentence(text: str) -> str:
    text = text.strip()
    if not text:
        return text
    text = text[0].upper() + text[1:]
    return text if text.endswith((".", "!", "?")) else text + "."
