"""Situation schemas: any answer they admit names only what exists (hypothesis), and the
guided decoder writes only answers they admit (with a model of random logits)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hrtml_plugins.llm_backends.guided import Decoder, Vocab
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrtml_core.graph.subtask import TaskType
from hrtml_core.reasoning.checks import check_answer
from hrtml_core.reasoning.requests import RESPONSE_MODELS, RequestKind
from hrtml_core.reasoning.samples import trial_situation
from hrtml_core.reasoning.schemas import admits, answer_schema

LAYOUTS = ("easy", "medium", "hard", "cramped_room")
EXACT = (RequestKind.GENERATE_GRAPH, RequestKind.CLASSIFY, RequestKind.ASSIGN,
         RequestKind.JUDGE)
"""Kinds whose every admitted answer passes the game checks too (revise and suggest may
still be refused: a removal that breaks the recipe names only existing ids)."""


def values(schema: dict) -> st.SearchStrategy:
    """Every JSON value the schema subset admits."""
    if "const" in schema:
        return st.just(schema["const"])
    if "enum" in schema:
        return st.sampled_from(schema["enum"])
    if "anyOf" in schema:
        return st.one_of([values(b) for b in schema["anyOf"]])
    kind = schema["type"]
    if kind == "string":
        strings = st.text(min_size=schema.get("minLength", 0), max_size=schema.get("maxLength", 50))
        return strings.filter(str.strip) if "pattern" in schema else strings
    if kind == "object":
        return st.fixed_dictionaries({k: values(v) for k, v in schema["properties"].items()})
    if "prefixItems" in schema:
        return st.tuples(*(values(s) for s in schema["prefixItems"])).map(list)
    return st.lists(values(schema["items"]), min_size=schema.get("minItems", 0),
                    max_size=schema.get("maxItems", 8))


def situations():
    return st.builds(lambda kind, layout, step: (kind, trial_situation(kind, layout, step)),
                     st.sampled_from(list(RequestKind)), st.sampled_from(LAYOUTS),
                     st.integers(0, 11))


def _ids_named(answer) -> tuple[set[int], set[int]]:
    """Subtask ids and position ids an answer refers to."""
    data = answer.model_dump(mode="json")
    subtasks, positions = set(), set()
    for key in ("robot_subtask", "human_subtask"):
        if data.get(key) is not None:
            subtasks.add(data[key])
    subtasks |= set(data.get("finished_subtask_ids", []))
    for rev in data.get("revisions", []):
        subtasks |= {rev[k] for k in ("id", "after") if k in rev}
        subtasks |= set(rev.get("ids", [])) | set(rev.get("parents", [])) \
            | set(rev.get("children", []))
        if "counter" in rev:
            positions.add(rev["counter"])
        if "subtask" in rev:
            positions |= set(rev["subtask"]["targets"])
    return subtasks, positions


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_every_admitted_answer_names_only_what_exists(data):
    kind, s = data.draw(situations())
    schema = answer_schema(kind, s)
    value = data.draw(values(schema))
    assert admits(schema, value)
    answer = RESPONSE_MODELS[kind].model_validate(value)
    subtasks, positions = _ids_named(answer)
    existing = {n.id for n in s.graph.subtasks} if s.graph is not None else set()
    assert subtasks <= existing, (subtasks - existing)
    assert positions <= {p.id for p in s.layout.positions}
    for rev in getattr(answer, "revisions", []):
        if rev.op == "counter" or rev.op == "handoff":
            assert s.layout.positions[rev.counter].is_counter
        if rev.op in ("add", "emergency"):
            assert rev.subtask.id not in existing
            if rev.subtask.task_type == TaskType.MOVING:
                assert s.layout.is_free(tuple(rev.subtask.destination))
    if kind in EXACT:
        assert check_answer(kind, answer, s) == []


def test_assign_offers_only_open_feasible_subtasks_and_never_one_to_both():
    s = trial_situation(RequestKind.ASSIGN, "medium", 0)
    schema = answer_schema(RequestKind.ASSIGN, s)
    for branch in schema["anyOf"]:
        robot = branch["properties"]["robot_subtask"]["const"]
        human = branch["properties"]["human_subtask"]
        humans = human.get("enum", [human.get("const")])
        assert robot is None or robot not in humans
    judge = answer_schema(RequestKind.JUDGE, trial_situation(RequestKind.JUDGE, "easy", 0))
    finished = judge["properties"]["finished_subtask_ids"]
    assert finished["items"] == {"enum": [0, 2, 4]}  # the three gets of an onion there
    assert finished["maxItems"] == 1  # one event: at most one finished


class RandomEngine:
    """A model with random logits over a tiny vocabulary (characters and some merges)."""

    PIECES = [chr(i) for i in range(32, 127)] + ["on", "ion", ", ", '",', "12", ""]

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.fed: list[int] = []

    def tokenize(self, text: str) -> list[int]:
        return [self.PIECES.index(c) for c in text]

    def feed(self, tokens: list[int]) -> None:
        self.fed += tokens

    def logits(self) -> np.ndarray:
        return self.rng.normal(size=len(self.PIECES)) * 3

    def pieces(self) -> list[str]:
        return self.PIECES


VOCAB = Vocab(RandomEngine.PIECES)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(situations(), st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.7]))
def test_the_decoder_writes_only_admitted_json(case, seed, temperature):
    kind, s = case
    schema = answer_schema(kind, s)
    engine = RandomEngine(seed)
    decoder = Decoder(engine, VOCAB, temperature=temperature, seed=seed, max_tokens=10**6)
    text = decoder.decode(schema)
    value = json.loads(text)
    assert admits(schema, value), text
    RESPONSE_MODELS[kind].model_validate(value)
    assert "".join(RandomEngine.PIECES[t] for t in engine.fed) == text[:len(
        "".join(RandomEngine.PIECES[t] for t in engine.fed))]  # fed text is the answer's


def test_admits_refuses_what_the_schema_leaves_out():
    s = trial_situation(RequestKind.ASSIGN, "easy", 0)
    schema = answer_schema(RequestKind.ASSIGN, s)
    assert not admits(schema, {"robot_subtask": 99, "human_subtask": None, "instruction": ""})
    assert not admits(schema, {"robot_subtask": 0, "human_subtask": 0, "instruction": ""})
    assert admits(schema, {"robot_subtask": 0, "human_subtask": 2, "instruction": "Go."})
    with pytest.raises(ValueError):
        admits({"type": "number"}, 1)


def test_handoffs_offer_only_counters_on_the_way_that_both_chefs_reach():
    s = trial_situation(RequestKind.REVISE, "easy", 0)  # query type 1: the human asks
    schema = answer_schema(RequestKind.REVISE, s)
    handoffs = [b for b in schema["properties"]["revisions"]["items"]["anyOf"]
                if b["properties"]["op"]["const"] == "handoff"]
    assert handoffs
    for b in handoffs:
        # easy: the counters between the onion dispensers and the pots, not the walls'
        # (counter 5 is in the top wall: nobody can reach it)
        assert b["properties"]["counter"]["enum"] == [9, 10, 16, 17]


def _suggested(s) -> list[dict]:
    schema = answer_schema(RequestKind.SUGGEST, s)
    items = schema["properties"]["revisions"]["items"]
    return [b for b in items.get("anyOf", [items]) if b["properties"]["op"]["const"] == "handoff"]


def test_a_suggestion_offers_only_handoffs_that_save_steps():
    from hrtml_plugins.llm_backends.rules.suggest import find_handoff

    from hrtml_core.reasoning.schemas import MIN_SAVING, _saving

    # easy: every way is short, so a hand-off would save nobody anything: none offered,
    # and "no change" ([]) is what a suggestion can say
    easy = trial_situation(RequestKind.SUGGEST, "easy", 0)
    assert _suggested(easy) == [] and find_handoff(easy) is None
    assert admits(answer_schema(RequestKind.SUGGEST, easy), {
        "coordinator_suggestion": "Fine as it is.", "preference_suggestion": "",
        "revisions": []})
    hard = trial_situation(RequestKind.SUGGEST, "hard", 0)
    offered = _suggested(hard)
    assert offered
    graph = hard.graph
    for b in offered:
        props = b["properties"]
        get = graph.get(props["after"]["const"])
        dests = [t for k in graph.subtasks if get.id in k.parents and k.item == get.item
                 for t in k.targets]
        counters = props["counter"].get("enum", [props["counter"].get("const")])
        assert props["giver"]["const"] != props["taker"]["const"]
        assert all(_saving(hard, get, dests, c) >= MIN_SAVING for c in counters)
    rules = find_handoff(hard)  # the rules' own pick is among them
    assert any(b["properties"]["after"]["const"] in rules.get_ids
               and b["properties"]["giver"]["const"] == rules.giver
               and rules.counter in b["properties"]["counter"].get("enum", [])
               for b in offered)
