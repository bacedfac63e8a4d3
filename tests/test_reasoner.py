"""The call path: a backend that raises, hangs or answers garbage never breaks the game."""

from __future__ import annotations

import json
import time
from dataclasses import replace

import pytest
from helpers import start_situation as situation
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import (
    AssignmentAnswer,
    Completion,
    RequestKind,
)


class Scripted(Backend):
    """A backend that returns what it is told, in order, and keeps the requests."""

    name = "scripted"

    def __init__(self, *answers) -> None:
        self.answers = list(answers)
        self.requests = []

    def complete(self, request):
        self.requests.append(list(request.messages))
        answer = self.answers.pop(0) if self.answers else "{}"
        if isinstance(answer, Exception):
            raise answer
        if callable(answer):
            return answer()
        return Completion(text=answer, tokens_in=10, tokens_out=5)


def test_valid_json_answer_is_used():
    backend = Scripted(json.dumps({"robot_subtask": 0, "human_subtask": 2,
                                   "instruction": "Get an onion."}))
    result = Reasoner(backend, fallback=RulesBackend()).call(RequestKind.ASSIGN, situation())
    assert result.answer == AssignmentAnswer(robot_subtask=0, human_subtask=2,
                                             instruction="Get an onion.")
    rec = result.record
    assert (rec.outcome, rec.fallback, rec.attempts, rec.tokens_in) == ("ok", False, 1, 10)
    assert rec.backend == "scripted" and rec.kind == "assign"


def test_invalid_answer_is_retried_with_the_error_shown():
    backend = Scripted("not json at all",
                       json.dumps({"robot_subtask": 0, "human_subtask": 0}),
                       "```json\n" + json.dumps({"robot_subtask": 0, "human_subtask": 2})
                       + "\n```")
    result = Reasoner(backend, fallback=RulesBackend()).call(RequestKind.ASSIGN, situation())
    assert result.record.attempts == 3 and not result.record.fallback
    second, third = backend.requests[1], backend.requests[2]
    assert "refused" in second[-1]["content"] and "Invalid JSON" in second[-1]["content"]
    assert "cannot get the same subtask" in third[-1]["content"]


def test_game_check_refuses_unknown_and_infeasible_ids_then_falls_back():
    backend = Scripted(json.dumps({"robot_subtask": 99, "human_subtask": None}),
                       json.dumps({"robot_subtask": 1, "human_subtask": None}),  # a put,
                       json.dumps({"robot_subtask": 7, "human_subtask": None}))  # empty hands
    result = Reasoner(backend, fallback=RulesBackend()).call(RequestKind.ASSIGN, situation())
    rec = result.record
    assert rec.fallback and rec.outcome == "invalid" and rec.attempts == 3
    assert "subtask 99 does not exist" in rec.error
    assert "not ready" in rec.error
    assert result.answer.robot_subtask in (0, 2, 4)  # the rules backend's valid answer


def test_raising_backend_falls_back():
    backend = Scripted(RuntimeError("boom"), ValueError("bad"), KeyError("x"))
    result = Reasoner(backend, fallback=RulesBackend()).call(RequestKind.SUGGEST, situation())
    assert result.record.fallback and result.record.outcome == "error"
    assert "RuntimeError: boom" in result.record.error
    assert result.answer.coordinator_suggestion


def test_hanging_backend_is_cut_off_at_the_deadline():
    def hang():
        time.sleep(5)
        return Completion(text="{}")

    backend = Scripted(hang)
    reasoner = Reasoner(backend, fallback=RulesBackend(),
                        deadlines={RequestKind.CLASSIFY: 0.2})
    s = situation()
    s = replace(s, message="I will get the onions")
    start = time.perf_counter()
    result = reasoner.call(RequestKind.CLASSIFY, s)
    assert time.perf_counter() - start < 2
    assert result.record.fallback and result.record.outcome == "timeout"
    reasoner.close()


@pytest.mark.parametrize("kind", list(RequestKind))
def test_rules_backend_answers_every_kind_validly(kind):
    s = situation()
    s = replace(s, message="I'll take care of the dishes", query_type=2)
    result = Reasoner(RulesBackend()).call(kind, s)
    assert result.record.outcome == "ok" and not result.record.fallback
