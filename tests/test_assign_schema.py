"""The assign schema admits only the few best-ranked subtasks each free chef may take
(`reasoning.ranking`, the rules' own order), and every answer it admits passes the game
checks (hypothesis); what the rules would pick stays among the options."""

from __future__ import annotations

import pytest
from hrtml_plugins.llm_backends.rules.assign import assign as rules_assign
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_llm_schemas import values

from hrtml_core.graph.subtask import Status
from hrtml_core.reasoning.checks import check_answer
from hrtml_core.reasoning.requests import AssignmentAnswer, RequestKind
from hrtml_core.reasoning.samples import trial_situation
from hrtml_core.reasoning.schemas import ASSIGN_CHOICES, admits, answer_schema


def _assign_situations():
    """ASSIGN situations through a trial, with preferences and the human on a step."""
    def build(layout, step, prefer, busy_human):
        s = trial_situation(RequestKind.ASSIGN, layout, step)
        graph = s.graph
        for i, node in enumerate(graph.subtasks):
            if prefer and i % 3 == step % 3:
                node.preferred = ("human", "robot")[i % 2]
        free = ("robot", "human")
        assigned = {"robot": None, "human": None}
        ready = graph.ready()
        if busy_human and ready:
            graph.update(ready[0].id, status=Status.EXECUTING, assignee="human")
            free, assigned = ("robot",), {"robot": None, "human": ready[0].id}
        return s.__class__(**{**s.__dict__, "free": free, "assigned": assigned})
    return st.builds(build, st.sampled_from(("easy", "medium", "hard", "cramped_room")),
                     st.integers(0, 11), st.booleans(), st.booleans())


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_assign_situations(), st.data())
def test_the_narrowed_assign_schema_admits_only_answers_the_game_accepts(s, data):
    schema = answer_schema(RequestKind.ASSIGN, s)
    branches = schema.get("anyOf", [schema])
    robots = {b["properties"]["robot_subtask"]["const"] for b in branches} - {None}
    assert len(robots) <= ASSIGN_CHOICES
    for b in branches:
        human = b["properties"]["human_subtask"]
        assert len(set(human.get("enum", [human.get("const")])) - {None}) <= ASSIGN_CHOICES
    value = data.draw(values(schema))
    assert admits(schema, value)
    answer = AssignmentAnswer.model_validate(value)
    assert check_answer(RequestKind.ASSIGN, answer, s) == []


@pytest.mark.parametrize("layout", ["easy", "medium", "hard", "cramped_room"])
def test_the_narrowed_assign_schema_still_offers_what_the_rules_would_pick(layout):
    for step in range(12):
        s = trial_situation(RequestKind.ASSIGN, layout, step)
        picked = rules_assign(s)
        schema = answer_schema(RequestKind.ASSIGN, s)
        value = {"robot_subtask": picked.robot_subtask,
                 "human_subtask": picked.human_subtask, "instruction": ""}
        assert admits(schema, value), (layout, step, value)
