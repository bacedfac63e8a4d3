"""Text going in and out (issue 14, "Text"): messages any front end sends, questions and
their answers, the rules' misreadings, what reaches the terminal and trials.csv."""

from __future__ import annotations

import csv
import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrtml_core.cli import main
from hrtml_core.framework.humans import ScriptedHuman
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.framework.sink import MemorySink
from hrtml_core.store import Store, TickRecord, TrialInfo
from hrtml_core.text import clean_message, printable

EASY = (Path(__file__).parents[1] / "hrtml_core" / "layouts" / "easy.toml").read_text()


@pytest.fixture
def session(pm):
    s = Session(SessionConfig(layout="easy", mode="passive", backend="rules"), ScriptedHuman(),
                pm=pm, sink=MemorySink())
    s.start()
    return s


# -- going in ----------------------------------------------------------------------------


def test_an_unpaired_surrogate_is_read_not_a_crash(session):
    reply = session.say(json.loads('"put onion \\ud800 on counter 10"'))
    assert reply is not None and reply.query_type == 3
    session.tick()  # the call recorder writes the request as JSON
    (trial,) = session.sink.trials
    said = [m.text for t in trial.ticks for m in t.messages if m.sender == "human"]
    assert said == ["put onion \ufffd on counter 10"]
    assert session.say(json.loads('"\\ud800"')) is not None


def test_invalid_utf8_on_the_command_line():
    done = subprocess.run([sys.executable, "-m", "hrtml_core.cli", "chat", "--json", "-m",
                           b"put onion \xff on counter 10"], capture_output=True, check=False,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["query_type"] == 3


@pytest.mark.parametrize("text", ["", "   ", "\t\n", "\x1b[31m", "\u200b"])
def test_an_empty_message_is_an_error_in_chat_and_ignored_in_a_game(text, session, capsys):
    with pytest.raises(SystemExit) as info:
        main(["chat", "-m", "hello", "-m", text])
    assert info.value.code == 2
    assert capsys.readouterr().err.strip() == (
        "error: --message 2 is empty: say something for the robot to read")
    assert session.say(text) is None and session.human_messages == 0


def test_an_empty_message_in_the_browser_gets_a_notice(pm, session):
    from hrtml_core.web.game import Game, GameSettings

    sent = []
    game = Game(GameSettings(layout="easy", mode="passive", llm="rules"), pm=pm,
                emit=sent.append)
    game.session = session
    game._handle(type("M", (), {"type": "chat", "text": "  \x1b[2J "})())
    assert {"type": "notice", "text": "Empty message ignored."} in sent
    assert game.session.human_messages == 0


_hostile = st.lists(st.one_of(
    st.characters(codec=None, min_codepoint=0, max_codepoint=0x10FFFF),
    st.sampled_from(["\x1b", "\x1b[", "\x1b]0;", "\x07", "\ud800", "\udcff", "\u202e", "\r",
                     "\x9b", "counter 9999", "put onion on ", "nobody ", "never "])),
    max_size=20).map("".join)


@settings(max_examples=200, deadline=None)
@given(text=_hostile)
def test_any_text_is_cleaned_to_valid_one_line_unicode(text):
    out = clean_message(text)
    out.encode("utf-8")  # no surrogate left
    assert "\x1b" not in out and "\n" not in out and out == out.strip()
    assert clean_message(out) == out
    shown = printable(text)
    shown.encode("utf-8")
    assert "\x1b" not in shown and "\x07" not in shown and "\x9b" not in shown


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=_hostile)
def test_any_text_said_in_a_session_is_stored_and_never_raises(pm, text):
    s = Session(SessionConfig(layout="easy", mode="passive", backend="rules"), ScriptedHuman(),
                pm=pm, sink=MemorySink())
    s.start()
    s.say(text)
    s.tick()
    for record in s.sink.trials[0].ticks:
        record.model_dump_json()


# -- questions and answers ---------------------------------------------------------------


@pytest.mark.parametrize("answer,query_type,reply", [
    ("counter 10", 3, "counter 10"),  # the answer fills in the place
    ("put the onion on counter 10", 3, "counter 10"),  # a new complete instruction
    ("you take the onions", 2, "I'll get onions"),  # another instruction altogether
])
def test_an_answer_or_a_new_instruction_ends_the_question(session, answer, query_type, reply):
    first = session.say("put onion on counter 9999")
    assert first.query_type == 0 and first.awaiting
    second = session.say(answer)
    assert second.query_type == query_type and reply in second.text
    assert not second.awaiting and session.coordinator.pending_question is None


def test_the_same_question_is_never_asked_twice_in_a_row(session):
    asked = [session.say("put onion on counter 9999").text]
    for text in ("blah", "blah", "blah", "blah"):
        reply = session.say(text)
        asked.append(reply.text)
    assert all(a != b for a, b in itertools.pairwise(asked))


@pytest.mark.parametrize("message,question", [
    ("put onion on counter -1", "no position -1"),
    ("go to (-1, 2)", "no cell (-1, 2)"),
    ("always put the onions on counter 10, never use counter 10", "both to use counter 10"),
    ("stop, nobody takes onions", "Someone has to get onions"),
    ("no one gets the dishes", "Someone has to"),
    ("don't use counter 10", "can't keep off counter 10"),
    ("I take onions, I don't take onions", "both to get onions and not to"),
])
def test_negation_and_contradiction_are_a_question(session, message, question):
    reply = session.say(message)
    assert reply.query_type == 0 and question in reply.text, reply.text
    assert not reply.changes


# -- going out ---------------------------------------------------------------------------


def test_escape_sequences_in_a_layout_never_reach_the_terminal(tmp_path, capfd):
    path = tmp_path / "evil.toml"
    path.write_text(EASY.replace('name = "easy"', 'name = "\\u001b]0;pwned\\u0007\\u001b[2Jx"')
                    .replace('description = """', 'description = """\\u001b[31m', 1))
    with pytest.raises(SystemExit) as info:
        main(["layouts", "show", str(path)])
    assert info.value.code in (0, None)
    out = capfd.readouterr().out
    assert "\x1b" not in out and "\x07" not in out and out.startswith("x: 7x6")


def test_escape_sequences_in_an_error_are_stripped(capsys):
    with pytest.raises(SystemExit):
        main(["layouts", "show", "no\x1b[2Jsuch"])
    err = capsys.readouterr().err
    assert "\x1b" not in err and err.startswith("error: nosuch: no such layout")


def test_formula_cells_in_trials_csv_are_neutralised(tmp_path):
    pytest.importorskip("matplotlib")
    from hrtml_core.report import write_report

    db = tmp_path / "csv.db"
    with Store(db) as store:
        for layout in ("=1+2+cmd|x", "+sum", "-2", "@a", "easy"):
            trial = store.start_trial(TrialInfo(layout=layout, mode="passive", backend="rules",
                                                planner="greedy-dfs", human="browser", seed=1,
                                                seconds=1, ticks_planned=4, participant="=P1"))
            store.record_tick(trial, TickRecord(tick=0, robot_action="stay",
                                                human_action="stay", score=0))
            store.finish_trial(trial, 0, 0)
    report = write_report(db, tmp_path / "out")
    rows = list(csv.DictReader((report.out / "trials.csv").open(encoding="utf-8")))
    assert [r["layout"] for r in rows] == ["'=1+2+cmd|x", "'+sum", "'-2", "'@a", "easy"]
    assert {r["participant"] for r in rows} == {"'=P1"}
    assert rows[0]["score"] == "0"  # numbers stay numbers
