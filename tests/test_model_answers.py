"""A model's answer is used only when it says something: required fields, no strangers,
and no "do nothing" where something must be done (issue 14, model answers).

An empty object `{}` or an object of other fields used to be read as "assign nobody" /
"nothing finished" and counted as a valid answer, so a server answering `{}` kept the
robot idle and `hrtml llm check` printed ok. Now such answers are refused, retried with
the problem shown, and replaced by the rules fallback, which is counted.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sqlite3
import sys
from dataclasses import replace

import pytest
from helpers import start_situation as situation
from hrtml_plugins.llm_backends.rules.backend import RulesBackend
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from hrtml_core.cli import make_app
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.checks import check_answer, takeable
from hrtml_core.reasoning.requests import RESPONSE_MODELS, Completion, RequestKind
from hrtml_core.reasoning.samples import sample_situation, trial_situation

sys.path.insert(0, os.path.dirname(__file__))
from openai_stub_server import Reply, StubServer

needs_litellm = pytest.mark.skipif(importlib.util.find_spec("litellm") is None,
                                   reason="litellm not installed (pip install 'hrtml[openai]')")
runner = CliRunner()


class Answers:
    """A backend that gives the same JSON text every time, and counts the asks."""

    name = "scripted"
    inline = True

    def __init__(self, text: str) -> None:
        self.text = text
        self.asked = 0

    def complete(self, request) -> Completion:
        self.asked += 1
        return Completion(text=self.text)

    def check_ready(self) -> None:
        pass

    def close(self) -> None:
        pass


def rules_answer(kind: RequestKind) -> dict:
    """What the rules backend answers to the sample request of `kind` (a valid answer)."""
    s = sample_situation(kind, "easy", 1)
    answer = RulesBackend().complete(Reasoner(RulesBackend()).prepare(kind, s)).answer
    return json.loads(answer.model_dump_json())


EMPTY_LIKE = ["{}", '{"foo": "bar", "query_type": "seven"}', '{"foo": "bar"}', "[]", "null"]


@pytest.mark.parametrize("kind", list(RequestKind))
@pytest.mark.parametrize("text", EMPTY_LIKE)
def test_an_answer_without_its_fields_is_refused_then_replaced_and_counted(kind, text):
    backend = Answers(text)
    result = Reasoner(backend, fallback=RulesBackend()).call(
        kind, sample_situation(kind, "easy", 1))
    rec = result.record
    assert backend.asked == 3  # asked again with the problem shown, each time
    assert rec.fallback and rec.outcome == "invalid", rec
    assert result.answer == RulesBackend().complete(
        Reasoner(RulesBackend()).prepare(kind, sample_situation(kind, "easy", 1))).answer


@pytest.mark.parametrize(("kind", "text", "says"), [
    (RequestKind.ASSIGN, '{"robot_subtask": true, "human_subtask": null}', "not true or false"),
    (RequestKind.ASSIGN, '{"robot_subtask": 1.5, "human_subtask": null}', "integer"),
    (RequestKind.ASSIGN, '{"robot_subtask": NaN, "human_subtask": null}', "finite"),
    (RequestKind.ASSIGN, '{"robot_subtask": -1, "human_subtask": null}', "does not exist"),
    (RequestKind.ASSIGN, '{"robot_subtask": 0, "human_subtask": 0}', "same subtask"),
    (RequestKind.ASSIGN, "[" * 5000 + "]" * 5000, "Invalid JSON"),
    (RequestKind.JUDGE, '{"finished_subtask_ids": [true]}', "not true or false"),
    (RequestKind.JUDGE, '{"finished_subtask_ids": [1, 1]}', "listed more than once"),
    (RequestKind.JUDGE, '{"finished_subtask_ids": "1"}', "valid array"),
    (RequestKind.CLASSIFY, '{"query_type": true}', "not true or false"),
    (RequestKind.CLASSIFY, '{"query_type": "1"}', "0, 1, 2 or 3"),
    (RequestKind.CLASSIFY, '{"query_type": 0, "question": "  "}', "clarifying question"),
    (RequestKind.REVISE, '{"reply": " ", "revisions": []}', "'reply' is empty"),
    (RequestKind.SUGGEST, ('{"coordinator_suggestion": "", "preference_suggestion": "", '
                          '"revisions": []}'), "the suggestion is empty"),
    (RequestKind.GENERATE_GRAPH, '{"subtasks": []}', "serves the soup"),
])
def test_answers_that_say_nothing_or_the_wrong_thing_are_refused(kind, text, says):
    """A table of wrong answers seen from models (or one step from them): each is
    refused with a reason the model is shown, and the rules answer instead."""
    result = Reasoner(Answers(text), fallback=RulesBackend()).call(
        kind, sample_situation(kind, "easy", 1))
    assert result.record.fallback and result.record.outcome == "invalid"
    assert says in result.record.error, result.record.error


@pytest.mark.parametrize("kind", list(RequestKind))
def test_an_unknown_field_beside_valid_ones_is_refused(kind):
    answer = rules_answer(kind) | {"confidence": "very"}
    with pytest.raises(ValueError, match="confidence"):
        RESPONSE_MODELS[kind].model_validate(answer)


REQUIRED = {
    RequestKind.GENERATE_GRAPH: {"subtasks"},
    RequestKind.CLASSIFY: {"query_type"},
    RequestKind.REVISE: {"reply", "revisions"},
    RequestKind.SUGGEST: {"coordinator_suggestion", "revisions"},
    RequestKind.ASSIGN: {"robot_subtask", "human_subtask"},
    RequestKind.JUDGE: {"finished_subtask_ids"},
}
"""The fields whose absence would stand for a decision (or for no answer at all)."""


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(list(RequestKind)), data=st.data())
def test_dropping_any_required_field_makes_an_answer_invalid(kind, data):
    full = rules_answer(kind)
    kept = data.draw(st.sets(st.sampled_from(sorted(full))), label="kept")
    partial = {k: full[k] for k in kept}
    model = RESPONSE_MODELS[kind]
    if REQUIRED[kind] <= kept:
        model.model_validate(partial)  # optional text fields may be left out
    else:
        with pytest.raises(ValueError, match="Field required"):
            model.model_validate(partial)


def test_assigning_nobody_while_the_robot_could_work_is_refused():
    s = situation()  # the start: both chefs free, onions to fetch
    nobody = RESPONSE_MODELS[RequestKind.ASSIGN].model_validate(
        {"robot_subtask": None, "human_subtask": None, "instruction": ""})
    problems = check_answer(RequestKind.ASSIGN, nobody, s)
    assert problems and "free and can take ready subtask" in problems[0]
    # ... and nobody is a fine answer when no free chef can take anything
    busy = replace(s, free=())
    assert check_answer(RequestKind.ASSIGN, nobody, busy) == []
    one = RESPONSE_MODELS[RequestKind.ASSIGN].model_validate(
        {"robot_subtask": takeable(s, "robot", set())[0][0].id, "human_subtask": None})
    assert check_answer(RequestKind.ASSIGN, one, s) == []


@settings(max_examples=40, deadline=None)
@given(step=st.integers(min_value=0, max_value=120), layout=st.sampled_from(
    ["easy", "medium", "cramped_room"]))
def test_the_rules_never_assign_nobody_where_the_check_wants_someone(step, layout):
    """The check and the rules read 'who may take what' from one place (`takeable`), so
    the fallback's own answer is never refused, on any tick of a trial."""
    s = trial_situation(RequestKind.ASSIGN, layout, step)
    if s.graph is None or not s.free:
        return
    answer = RulesBackend().complete(Reasoner(RulesBackend()).prepare(RequestKind.ASSIGN,
                                                                      s)).answer
    assert check_answer(RequestKind.ASSIGN, answer, s) == []


# ------------------------------------------------- through a real server ----

@pytest.fixture
def empty_server(monkeypatch):
    """An OpenAI-compatible server whose every answer is `{}`, named by HRTML_LLM_BASE_URL
    as the docs show (no key needed)."""
    for name in ("OPENAI_API_KEY", "HRTML_LLM_API_KEY", "OPENAI_BASE_URL", "HRTML_LLM"):
        monkeypatch.delenv(name, raising=False)
    with StubServer(default=Reply.chat("{}")) as server:
        monkeypatch.setenv("HRTML_LLM_BASE_URL", server.url)
        yield server


@needs_litellm
def test_llm_check_against_a_server_answering_empty_objects_is_not_ok(empty_server):
    result = runner.invoke(make_app(), ["llm", "check", "--llm", "qwen2.5-7b-instruct",
                                        "--json"])
    assert result.exit_code == 1, result.output
    rows = json.loads(result.stdout)
    assert {r["kind"] for r in rows} == {k.value for k in RequestKind}
    assert not any(r["valid"] for r in rows)
    assert all(r["fallback"] and r["outcome"] == "invalid" for r in rows)
    assert empty_server.requests[0].body["model"] == "qwen2.5-7b-instruct"


@needs_litellm
def test_an_eval_against_empty_answers_falls_back_and_the_robot_works(empty_server, tmp_path):
    """The docs' example as written (`--llm qwen2.5-7b-instruct` with HRTML_LLM_BASE_URL):
    every call is a counted fallback, and the robot gets work from the rules."""
    db = tmp_path / "e.db"
    result = runner.invoke(make_app(), [
        "eval", "--llm", "qwen2.5-7b-instruct", "--layouts", "easy", "--modes", "passive",
        "--participants", "1", "--seconds", "10", "--workers", "1", "--db", str(db),
        "--json", "--quiet"])
    assert result.exit_code == 0, result.output
    [row] = json.loads(result.stdout)
    assert row["fallbacks_mean"] > 0
    with sqlite3.connect(db) as conn:
        calls = conn.execute("SELECT kind, fallback FROM backend_calls").fetchall()
        robot = conn.execute("SELECT count(*) FROM assignments WHERE chef = 'robot' "
                             "AND subtask_id IS NOT NULL").fetchone()[0]
    assert calls and all(fallback for _, fallback in calls)
    assert {"assign", "generate_graph"} <= {kind for kind, _ in calls}
    assert robot > 0  # `{}` used to read as "assign nobody": the robot never worked


def test_a_bare_model_name_needs_a_base_url(monkeypatch):
    monkeypatch.delenv("HRTML_LLM_BASE_URL", raising=False)
    result = runner.invoke(make_app(), ["llm", "which", "--llm", "qwen2.5-7b-instruct"])
    assert result.exit_code == 2 and "unknown --llm value" in result.output
    monkeypatch.setenv("HRTML_LLM_BASE_URL", "http://127.0.0.1:9/v1")
    result = runner.invoke(make_app(), ["llm", "which", "--llm", "qwen2.5-7b-instruct"])
    assert result.exit_code == 0 and result.output.startswith("litellm")
    result = runner.invoke(make_app(), ["llm", "which", "--llm", "rules"])
    assert result.output.startswith("rules")  # registered names still win
