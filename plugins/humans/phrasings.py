"""What a simulated human says on its own: a small table of natural phrasings.

Each row is one thing a player might type, when it makes sense to type it,
and a plainer restatement for when the robot asks what was meant. Every text
must be understood by the rules Coordinator (a non-zero query type), which
`tests/test_humans.py` checks on every built-in layout. `HELP_ASKS` are the requests
for help a lost person makes (answered with their next step, query type 0).

Preferences follow a *persona* fixed per simulated human: "ingredients" (the
human fetches and cooks, the robot plates and serves) or "serving" (the
other way round), so one player does not contradict itself.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from hrtml_core.framework.humans import HumanView
from hrtml_core.kitchen.state import Soup

Persona = Literal["ingredients", "serving"]
PERSONAS: tuple[Persona, ...] = ("ingredients", "serving")


def _robot_near(view: HumanView) -> bool:
    """The robot stands next to the human: the moment to ask it to step aside."""
    me, robot = view.state.chefs[view.chef].cell, view.state.chefs[view.layout.seats.other(view.chef)].cell
    return abs(me[0] - robot[0]) + abs(me[1] - robot[1]) <= 1


def _pots(view: HumanView) -> list[Soup]:
    return [view.state.objects.get(p.cell) for p in view.layout.pots
            if isinstance(view.state.objects.get(p.cell), Soup)]


def _pot_full(view: HumanView) -> bool:
    """A pot holds a whole soup and is not cooking yet."""
    cap = view.layout.rules.pot_capacity
    return any(s.is_idle and len(s.ingredients) >= cap for s in _pots(view))


def _soup_ready(view: HumanView) -> bool:
    return any(s.is_ready for s in _pots(view))


def _always(view: HumanView) -> bool:
    return True


WHEN: dict[str, Callable[[HumanView], bool]] = {
    "always": _always, "robot_near": _robot_near, "pot_full": _pot_full,
    "soup_ready": _soup_ready,
}


@dataclass(frozen=True)
class Phrasing:
    text: str
    kind: Literal["preference", "request"]
    """A preference is said once per trial; a request again after a cool-down."""
    persona: Persona | None
    """Preferences belong to a persona; requests (None) to everyone."""
    when: str
    """A key of `WHEN`: the situation the text makes sense in."""
    plain: str
    """The restatement given when the robot asks what was meant."""
    needs: tuple[str, ...] = ()
    """Facts (knowledge.py) a person must know to say it: one does not offer to plate
    soups without knowing that soups are plated."""


PHRASINGS: tuple[Phrasing, ...] = (
    # persona "ingredients": I fetch and cook, you plate and serve
    Phrasing("I'll handle the onions", "preference", "ingredients", "always",
             "I will get the onions"),
    Phrasing("let me take care of the ingredients", "preference", "ingredients", "always",
             "I will get the ingredients"),
    Phrasing("I'll do the cooking", "preference", "ingredients", "always",
             "I will cook", needs=("step:cook",)),
    Phrasing("can you get the dishes?", "preference", "ingredients", "always",
             "you get the dishes"),
    Phrasing("you do the serving", "preference", "ingredients", "always",
             "you serve the soup"),
    Phrasing("could you take care of the plates?", "preference", "ingredients", "always",
             "you get the dishes"),
    # persona "serving": I plate and serve, you fetch and cook
    Phrasing("I'll do the serving", "preference", "serving", "always",
             "I will serve the soup", needs=("step:plate",)),
    Phrasing("I'll get the dishes", "preference", "serving", "always",
             "I will get the dishes", needs=("step:plate",)),
    Phrasing("let me handle the plates", "preference", "serving", "always",
             "I will get the dishes", needs=("step:plate",)),
    Phrasing("you get the ingredients", "preference", "serving", "always",
             "you get the onions"),
    Phrasing("can you get the onions?", "preference", "serving", "always",
             "you get the onions"),
    Phrasing("you do the cooking", "preference", "serving", "always",
             "you cook"),
    # one-off requests, when the situation calls for them
    Phrasing("please move out of my way", "request", None, "robot_near",
             "move out of my way"),
    Phrasing("can you step aside?", "request", None, "robot_near",
             "move out of my way"),
    Phrasing("you're in my way", "request", None, "robot_near",
             "move out of my way"),
    Phrasing("start the pot now", "request", None, "pot_full",
             "start cooking the pot now"),
    Phrasing("could you start cooking now?", "request", None, "pot_full",
             "start cooking the pot now"),
    Phrasing("can you serve the soup right now?", "request", None, "soup_ready",
             "serve the soup now"),
)

HELP_ASKS: tuple[str, ...] = (
    "what should I do?", "what now?", "what do I do now?", "what next?", "help",
    "whats my job?", "wat should i do",
)
"""What a lost person types to ask for help (the rules backend answers with their next
step, rules/next_step.py; tests/test_humans.py checks it reads every one so)."""

REQUEST_COOLDOWN_SECONDS = 10.0
"""A request is not repeated within this much game time (the robot needs time to do it)."""

YES: tuple[str, ...] = ("yes", "sounds good", "okay", "sure")
NO: tuple[str, ...] = ("no", "no thanks", "not now")
