"""Messages that deny or contradict themselves: a question, never an inverted action.

"Nobody takes onions" cannot be done (someone has to), and reading it as a
preference of the other chef turns it into its opposite. "Always put the
onions on counter 10, never use counter 10" asks for two things that cannot
both hold. The rules backend asks which is meant (query type 0) instead of
acting on one half (see `understand._decide`).
"""

from __future__ import annotations

import itertools

from hrtml_plugins.llm_backends.rules.clauses import Clause
from hrtml_plugins.llm_backends.rules.meaning import describe_work
from hrtml_plugins.llm_backends.rules.places import Mention

NOBODY = frozenset({"nobody", "noone", "neither", "none"})
_DENY = frozenset({"not", "never", "no", "without", "avoid"})


def _denied_places(tokens: list[str]) -> tuple[set[int], set[int]]:
    """Mention indices said with a negation just before them ("never use @1"), and the rest."""
    denied, said = set(), set()
    for i, tok in enumerate(tokens):
        if tok.startswith("@") and tok[1:].isdigit():
            before = []
            for t in reversed(tokens[max(0, i - 4):i]):
                if t.startswith("@") or t in ",;.":
                    break
                before.append(t)
            (denied if _DENY & set(before) else said).add(int(tok[1:]))
    return denied, said


def conflict_question(tokens: list[str], clauses: list[Clause],
                      mentions: list[Mention]) -> str | None:
    """The clarifying question for a self-denying or contradictory message, else None."""
    words = set(tokens)
    nobody = bool(words & NOBODY) or any(
        a == "no" and b == "one" for a, b in itertools.pairwise(tokens))
    work = [c for c in clauses if c.content]
    if nobody and work:
        what = describe_work(list(dict.fromkeys(i for c in work for i in c.items)),
                             list(dict.fromkeys(a for c in work for a in c.actions)))
        return (f"Someone has to {what} for the soup. Should you or I do it, or should I "
                "change something else?")
    denied_at, said_at = _denied_places(tokens)
    pid = {i: mentions[i].pid for i in denied_at | said_at if i < len(mentions)}
    both = {pid[i] for i in denied_at if pid.get(i) is not None} & \
        {pid[i] for i in said_at if pid.get(i) is not None}
    if both:
        where = next(mentions[i].text for i in denied_at if pid.get(i) in both)
        return f"You asked me both to use {where} and not to use it. Which do you mean?"
    if denied_at:  # "don't use counter 10": not a request to use it
        where = mentions[min(denied_at)].text
        return (f"I can't keep off {where} yet. Which counter should we use instead, or what "
                "should change?")
    said = [c for c in clauses if not c.negated]
    denied = [c for c in clauses if c.negated]
    for no in denied:
        for yes in said:
            places = {mentions[i].pid for i in no.places} & {mentions[i].pid for i in yes.places}
            places.discard(None)
            if places:
                where = mentions[next(i for i in no.places if mentions[i].pid in places)].text
                return (f"You asked me both to use {where} and not to use it. Which do you "
                        "mean?")
            same_items = set(no.items) & set(yes.items)
            if same_items and no.subject == yes.subject and not (no.places or yes.places) \
                    and set(no.actions) & set(yes.actions):
                what = describe_work(sorted(same_items), list(no.actions))
                return f"You said both to {what} and not to. Which one do you mean?"
    return None
