"""A request for help ("what should I do?", "what now?", "help"): the human's next step.

A lost person asks the robot what to do. Asking back "do you want to change the
plan?" helps nobody, so the answer is the step the Manager would give the human
now, worded as the Manager's instruction (`reasoning.instructions.instruction`):
the step the human already has, else the rules Manager's next assignment for them
(`assign.assign`, a free robot picking first). The answer is a statement, never a question, so the Coordinator
leaves nothing pending (the next message is a new one, not an answer to this).

Requests are recognised on the normalized text (normalize.py) by whole-message
patterns, with the typos people make in these few words folded first.
"""

from __future__ import annotations

import re
from dataclasses import replace

from hrtml_plugins.llm_backends.rules.assign import assign

from hrtml_core.graph.subtask import Status
from hrtml_core.reasoning.instructions import instruction
from hrtml_core.reasoning.requests import Situation

NO_PLAN = "Follow the plan on screen: take the first open step you can reach."
"""The answer without a plan or kitchen to read the next step from."""
NOTHING_NOW = ("Nothing is ready for you right now: stay out of my way, and I'll tell you "
               "when there is.")

_TYPOS = {
    "wat": "what", "wht": "what", "waht": "what", "wut": "what", "whta": "what",
    "hwat": "what", "wha": "what", "shoud": "should", "shold": "should", "shud": "should",
    "shld": "should", "shoudl": "should", "sould": "should", "shuold": "should",
    "nxt": "next", "nex": "next", "enxt": "next", "nwo": "now", "noe": "now", "nw": "now",
    "hlep": "help", "halp": "help", "hepl": "help", "hlp": "help", "plz": "please",
    "doo": "do", "od": "do", "jb": "job", "ihandle": "my job",
}
_FILLER = {"so", "okay", "ok", "um", "uh", "hmm", "hey", "robot", "please", "then", "well",
           "and", "but", "sorry", "again", "exactly", "actually", "right"}
_WHAT = r"what"
_ME = r"(i|we)"
_WHEN = r"( (now|next|then|first|here))?"
_PATTERNS = [
    (rf"{_WHAT} (should|must|can|will|would|could|do|am|are) {_ME}( supposed to| meant to)?"
     rf" (do|be doing){_WHEN}"),
    rf"{_WHAT} {_ME} (will|should) do{_WHEN}",        # "what shall i do" normalizes to will
    rf"{_WHAT} (now|next|then)",
    r"now what",
    (rf"{_WHAT} (is|was) (next|my job|my next (step|task|job)|my (task|role)|the next step"
     r"( for me)?)"),
    rf"{_WHAT} my job",
    rf"{_WHAT} (do|should) you want me to do{_WHEN}",
    rf"{_WHAT} to do{_WHEN}",
    rf"(tell|show) me what to do{_WHEN}",
    r"give me (a|something|a job|a task|something to do)( to do)?",
    rf"{_ME} (am|are) (lost|stuck|confused)",
    rf"{_ME} do not know what to do{_WHEN}",
    r"help( me| us)?( out)?",
    r"(any )?(advice|hint|tips?|ideas?)",
    r"where should i go( now| next)?",
]
_REQUEST = re.compile(r"^(" + "|".join(f"(?:{p})" for p in _PATTERNS) + r")$")


def asks_for_help(text: str) -> bool:
    """Whether a normalized message asks what the human should do (and nothing else)."""
    words = [_TYPOS.get(w, w) for w in re.findall(r"[a-z@0-9]+", text)]
    words = [w for w in " ".join(words).split() if w not in _FILLER]
    return bool(words) and bool(_REQUEST.match(" ".join(words)))


def next_step_answer(situation: Situation) -> str:
    """The human's next step as the Manager would say it (their current one if they have one)."""
    graph = situation.graph
    if graph is None or situation.state is None:
        return NO_PLAN
    human = situation.assigned.get("human")
    step = graph.get(human) if human is not None and human in graph else None
    if step is not None and step.status != Status.SUCCESS:
        cell = situation.state.chefs[situation.human].cell
        return instruction(step, situation.layout, cell, situation.costs)
    # The Manager's next assignment: a free robot picks first, so the step named is not
    # the one the robot is about to take.
    free = tuple(who for who in ("robot", "human")
                 if who == "human" or situation.assigned.get("robot") is None)
    answer = assign(replace(situation, free=free))
    return answer.instruction if answer.human_subtask is not None else NOTHING_NOW
