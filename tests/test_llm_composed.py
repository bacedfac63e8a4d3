"""The composed path of the local backend: whatever the model chooses, the answer code
composes around it is admitted by the situation schema, and for the exact kinds passes
the game checks (hypothesis, with the decoder over random logits)."""

from __future__ import annotations

import json

from hrtml_plugins.llm_backends.composed import (
    CHANGE,
    Texts,
    choices,
    choices_for,
    compose,
    compose_for,
)
from hrtml_plugins.llm_backends.guided import Decoder
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_llm_schemas import EXACT, VOCAB, RandomEngine, situations, values

from hrtml_core.reasoning.checks import check_answer
from hrtml_core.reasoning.requests import RESPONSE_MODELS, RequestKind
from hrtml_core.reasoning.samples import trial_situation
from hrtml_core.reasoning.schemas import admits, answer_schema


def _composed(kind, s, chosen):
    schema = answer_schema(kind, s)
    value = compose_for(kind, schema, chosen, Texts(kind, s))
    assert admits(schema, value), value
    answer = RESPONSE_MODELS[kind].model_validate(value)
    if kind in EXACT:
        assert check_answer(kind, answer, s) == []
    return value


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_choice_composes_to_an_admitted_answer(data):
    kind, s = data.draw(situations())
    asked = choices_for(kind, answer_schema(kind, s))
    chosen = None if asked is None else data.draw(values(asked))
    _composed(kind, s, chosen)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(situations(), st.integers(0, 2**32 - 1))
def test_the_decoder_under_a_choice_schema_composes_valid_answers(case, seed):
    kind, s = case
    asked = choices_for(kind, answer_schema(kind, s))
    if asked is None:
        return
    text = Decoder(RandomEngine(seed), VOCAB, max_tokens=10**6).decode(asked)
    _composed(kind, s, json.loads(text))


def test_the_choice_schema_leaves_out_consts_and_texts():
    s = trial_situation(RequestKind.GENERATE_GRAPH, "easy", 0)
    asked = choices(answer_schema(RequestKind.GENERATE_GRAPH, s))
    steps = asked["properties"]["subtasks"]["prefixItems"]
    # Only the onion gets are a choice in easy (two dispensers; one dish dispenser).
    assert [st["properties"]["name"]["const"] for st in steps] == ["Get onion"] * 3
    assert all(set(st["properties"]) == {"name", "targets"} for st in steps)
    graph = compose(answer_schema(RequestKind.GENERATE_GRAPH, s),
                    {"subtasks": [{"name": "Get onion", "targets": [14]}] * 3},
                    Texts(RequestKind.GENERATE_GRAPH, s))
    assert len(graph["subtasks"]) == 10 and graph["subtasks"][0]["targets"] == [14]
    assign = choices(answer_schema(RequestKind.ASSIGN, trial_situation(
        RequestKind.ASSIGN, "easy", 0)))
    for branch in assign["anyOf"]:
        assert set(branch["properties"]) == {"robot_subtask", "human_subtask"}


def test_texts_say_what_was_chosen():
    s = trial_situation(RequestKind.ASSIGN, "easy", 0)
    value = _composed(RequestKind.ASSIGN, s, {"robot_subtask": 0, "human_subtask": 2})
    assert value["instruction"].startswith("Please get an onion from the onion dispenser")
    r = trial_situation(RequestKind.REVISE, "easy", 0)
    schema = answer_schema(RequestKind.REVISE, r)
    handoff = next(b for b in schema["properties"]["revisions"]["items"]["anyOf"]
                   if b["properties"]["op"]["const"] == "handoff")
    counter = handoff["properties"]["counter"]["enum"][0]
    after = handoff["properties"]["after"]["const"]
    rev = {"op": "handoff", "after": after, "counter": counter, "giver": "robot",
           "taker": "human"}
    value = compose(schema, {"revisions": [rev]}, Texts(RequestKind.REVISE, r))
    assert value["reply"] == f"I will leave the onions on counter {counter} for you."


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["easy", "medium", "hard", "cramped_room"]), st.integers(0, 11),
       st.data())
def test_a_suggestion_is_first_a_choice_of_change_with_none_among_them(layout, step, data):
    s = trial_situation(RequestKind.SUGGEST, layout, step)
    schema = answer_schema(RequestKind.SUGGEST, s)
    asked = choices_for(RequestKind.SUGGEST, schema)
    words = [b["properties"][CHANGE]["const"] for b in asked["anyOf"]]
    assert words[0] == "none" and "split" in words  # notes can always be suggested
    assert ("handoff" in words) == (layout == "hard")  # the other kitchens: short ways
    none = _composed(RequestKind.SUGGEST, s, {CHANGE: "none"})
    assert none["revisions"] == [] and none["coordinator_suggestion"].strip()
    answer = RESPONSE_MODELS[RequestKind.SUGGEST].model_validate(none)
    assert check_answer(RequestKind.SUGGEST, answer, s) == []  # "no change" is accepted
    picked = data.draw(values(asked))
    value = _composed(RequestKind.SUGGEST, s, picked)
    assert (value["revisions"] == []) == (picked[CHANGE] == "none")
    if picked[CHANGE] == "handoff":
        assert value["revisions"][0]["op"] == "handoff"
        assert value["coordinator_suggestion"].startswith(("I could leave", "You could leave"))
