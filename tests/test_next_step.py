"""Asking the robot "what should I do?": the answer is the human's next step, and nothing else.

A lost player (or a simulated one) asks for help; the rules Coordinator answers with
the step the Manager would give them, worded as its instruction, changes no plan,
and waits for nothing (the next message is a new one, not an answer).
"""

from __future__ import annotations

import pytest
from helpers import built_in_pm
from hrtml_plugins.llm_backends.rules.assign import pick
from hrtml_plugins.llm_backends.rules.next_step import NOTHING_NOW
from hrtml_plugins.llm_backends.rules.understand import classify

from hrtml_core.framework.humans import ScriptedHuman
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.reasoning.instructions import instruction

ASKS = ["what should I do?", "what now?", "what next", "help", "what do I do now",
        "what's my job", "waht shoud i do?", "wat now", "hlep", "I'm lost"]


def _session(layout: str = "easy") -> Session:
    session = Session(SessionConfig(layout=layout, mode="passive"), ScriptedHuman(),
                      pm=built_in_pm())
    session.start()
    return session


def _plan(session: Session) -> list[tuple]:
    return [(s.id, s.status, s.assignee, s.preferred, tuple(s.parents))
            for s in session.coordinator.graph.subtasks]


@pytest.mark.parametrize("layout", ["easy", "medium", "hard"])
@pytest.mark.parametrize("message", ASKS)
def test_help_request_is_answered_with_the_managers_next_assignment_for_the_human(
        layout, message):
    session = _session(layout)
    situation = session._situation(message=message)
    assert situation.assigned.get("robot") is None  # free: the Manager lets it pick first
    robot = pick(situation, "robot", set())
    step = pick(situation, "human", {robot.id})
    assert step is not None and step.id != robot.id
    expected = instruction(step, session.layout, session.state.chefs[session.seats.human].cell,
                           session.costs)
    c = classify(message, situation)
    assert c.query_type == 0 and c.question == expected


@pytest.mark.parametrize("message", ["what should I do?", "what now?", "help"])
def test_the_answer_changes_no_plan_and_leaves_nothing_pending(message):
    session = _session()
    before = _plan(session)
    reply = session.say(message)
    assert reply is not None and reply.kind == "answer" and not reply.awaiting
    assert reply.text.startswith("Please ") and "?" not in reply.text
    assert not reply.changes and not reply.revisions and _plan(session) == before
    assert not session.conversation_open and session.coordinator.pending_question is None
    # the next message is read on its own (not as an answer to a question never asked)
    follow = session.say("I'll get the onions")
    assert follow is not None and follow.kind == "reply" and follow.query_type == 2


def test_the_answer_is_the_step_the_human_already_has():
    session = _session()
    for _ in range(5):
        session.tick()
    sid = session.manager.assigned_to("human")
    assert sid is not None
    step = session.coordinator.graph.get(sid)
    cell = session.state.chefs[session.seats.human].cell
    reply = session.say("what should i do now")
    assert reply.text == instruction(step, session.layout, cell, session.costs)


def test_with_nothing_open_for_the_human_the_answer_says_so():
    session = _session()
    situation = session._situation(message="what now?")
    for s in session.coordinator.graph.subtasks:
        s.assignee = "robot"  # everything taken by the robot
    assert classify("what now?", situation).question == NOTHING_NOW


def test_a_question_about_the_plan_still_waits_for_its_answer():
    session = _session()
    reply = session.say("hmm")
    assert reply.kind == "question" and reply.awaiting and session.conversation_open


def test_hrtml_chat_labels_the_next_step_an_answer():
    from typer.testing import CliRunner

    from hrtml_core.cli import make_app

    result = CliRunner().invoke(make_app(), ["chat", "-m", "what now?", "-m", "hello"],
                                obj=built_in_pm())
    assert result.exit_code == 0, result.output
    lines = [line for line in result.stdout.splitlines() if line.startswith("robot (")]
    assert lines[0].startswith("robot (answer): Please ")
    assert lines[1].startswith("robot (unsure): ")  # a greeting still gets its question
