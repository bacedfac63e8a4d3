"""A lost simulated person asks the robot what to do, and acts on the answer.

Lost is a knowledge gap: nothing on the plan they know how to do. With the chat
open they ask at their `asking` rate; the robot's answer (their next step, worded as
an instruction) is read and trusted as an instruction is.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from helpers import built_in_pm
from hrtml_plugins.humans.person import SimHuman
from hrtml_plugins.humans.phrasings import HELP_ASKS
from hrtml_plugins.humans.reading import read_instruction
from hrtml_plugins.llm_backends.rules.meaning import Intent
from hrtml_plugins.llm_backends.rules.next_step import NOTHING_NOW
from hrtml_plugins.llm_backends.rules.understand import understand

from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen import Kitchen, load_layout

LOST = {"knowledge": 0.0, "learning": 0.0, "initiative": 0.0, "trust": 1.0}


def _play(mode: str, params: dict, seconds: float = 30, layout: str = "easy",
          seed: int = 1) -> tuple[Session, SimHuman]:
    lay = load_layout(layout)
    human = SimHuman(lay, lay.seats.human, seed, params)
    session = Session(SessionConfig(layout=layout, mode=mode, human="sim", seed=seed,
                                    seconds=seconds), human, pm=built_in_pm())
    session.run()
    return session, human


@pytest.mark.parametrize("layout", ["easy", "medium", "hard", "cramped_room"])
def test_every_request_for_help_is_read_as_one(layout):
    lay = load_layout(layout)
    state = Kitchen(lay).reset()
    for text in HELP_ASKS:
        u = understand(text, lay, state, lay.robot)
        assert u.query_type == 0 and u.intent == Intent.NEXT_STEP, text


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_lost_persons_every_request_is_answered_with_a_step_or_nothing_now(seed):
    _, human = _play("passive", {**LOST, "asking": 30.0}, seconds=60, seed=seed)
    asked = [t for t in human.said if t in HELP_ASKS]
    assert asked and len(asked) == human.asked_help
    answers = [m for m in human.heard if m.kind == "answer"]
    assert len(answers) == len(asked)  # every request answered, none left waiting
    assert all(not m.awaiting for m in answers)
    assert all(read_instruction(m.text) is not None or m.text == NOTHING_NOW
               for m in answers)


def test_a_lost_person_follows_the_step_the_answer_names():
    """Asked at the start, when onions are ready for them: the answer names a step, and
    the person (trust 1, knowing nothing of the plan) goes and does it."""
    lay = load_layout("easy")
    human = SimHuman(lay, lay.seats.human, 1, {**LOST, "asking": 0.0})
    session = Session(SessionConfig(layout="easy", mode="passive", human="sim", seed=1,
                                    seconds=60), human, pm=built_in_pm())
    session.start()
    human.lost = True
    text = human._ask_for_help(session.human_view())  # what they would say, now
    assert text in HELP_ASKS
    reply = session.say(text)
    assert reply is not None and reply.kind == "answer"
    assert read_instruction(reply.text) is not None  # a step, worded as an instruction
    for _ in range(120):
        session.tick()
    assert human.followed >= 1


def test_nobody_asks_at_rate_zero_or_with_the_chat_closed():
    _, quiet = _play("passive", {**LOST, "asking": 0.0}, seconds=60)
    assert quiet.asked_help == 0 and not any(t in HELP_ASKS for t in quiet.said)
    _, closed = _play("inactive", {**LOST, "asking": 30.0})
    assert closed.asked_help == 0 and not closed.said


def test_no_request_with_an_instruction_on_screen_nor_twice_within_the_cool_down():
    lay = load_layout("easy")
    human = SimHuman(lay, lay.seats.human, 1, {**LOST, "asking": 60.0})
    session = Session(SessionConfig(layout="easy", mode="passive", human="sim", seed=1),
                      human, pm=built_in_pm())
    session.start()
    view = session.human_view()
    human.lost = True
    shown = replace(view, instruction="Please get an onion from the onion dispenser at (6, 2).")
    assert human._ask_for_help(shown) is None
    assert human._ask_for_help(view) in HELP_ASKS
    assert human._ask_for_help(view) is None  # the cool-down
    human.lost = False
    later = replace(view, tick=view.tick + 10_000)
    assert human._ask_for_help(later) is None  # not lost: nothing to ask
