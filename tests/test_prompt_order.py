"""Every prompt of the default and small sets opens with its static part: rendered
byte-identical on every call of its template in a trial, holding no text that changes.
Then comes the plan's structure (its steps: ids, names, places, parents, notes), the same
on every call between two revisions; then what changes every call (statuses, the chefs,
the message)."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hrtml_prompts import default_prompt_set, small_prompt_set

from hrtml_core.graph.revisions import InsertHandoff
from hrtml_core.graph.subtask import Status
from hrtml_core.reasoning.context import build_context
from hrtml_core.reasoning.prompts import (
    STATIC_VARIABLES,
    STRUCTURE_VARIABLES,
    VARIABLES,
    Messages,
    template_name,
)
from hrtml_core.reasoning.requests import RequestKind
from hrtml_core.reasoning.samples import trial_situation

SETS = {"default": default_prompt_set, "small": small_prompt_set}
CASES = [(name, kind, q) for name in SETS for kind in RequestKind
         for q in ((1, 2, 3) if kind == RequestKind.REVISE else (1,))]


def _render(set_name: str, kind: RequestKind, layout: str, step: int) -> Messages:
    situation = trial_situation(kind, layout, step)
    context = build_context(kind, situation)
    return SETS[set_name]().render(kind, context)


@pytest.mark.parametrize(("set_name", "kind", "query_type"), CASES)
def test_static_part_is_byte_identical_across_a_trial(set_name, kind, query_type):
    steps = [s for s in range(12) if (1 + s % 3) == query_type or kind != RequestKind.REVISE]
    rendered = [_render(set_name, kind, "medium", s) for s in steps[:4]]
    statics = {m.static_text() for m in rendered}
    assert len(statics) == 1, f"{set_name}/{kind.value}: the static part changed"
    static = statics.pop()
    assert rendered[0][0]["role"] == "system" and rendered[0][0]["content"] in static
    whole = ["\n".join(m["content"] for m in r) for r in rendered]
    assert len(set(whole)) > 1 or kind == RequestKind.GENERATE_GRAPH, "the calls did not differ"
    for r in rendered:  # the static part is long: everything but the data of the call
        i, n = r.static
        assert i == len(r) - 1 and n > 0.3 * len(r[i]["content"]) or set_name == "small", r.static
        assert n > 0


@pytest.mark.parametrize(("set_name", "kind", "query_type"), CASES)
def test_static_part_ends_where_the_first_changing_variable_starts(set_name, kind, query_type):
    ps = SETS[set_name]()
    template = ps.templates[template_name(kind, query_type)]
    index, head = template.static_split(ps.dynamic_names())
    used = set(head.get_identifiers())
    for _, text in template.messages[:index]:
        used |= set(text.get_identifiers())
    for name in used:
        if name in VARIABLES:
            assert name in STATIC_VARIABLES, f"{template.path}: ${name} in the static part"
        else:
            partial = ps.partials[name]
            assert set(partial.get_identifiers()) <= STATIC_VARIABLES, f"${name} changes"


def test_static_parts_differ_between_layouts():
    a = _render("small", RequestKind.ASSIGN, "easy", 0).static_text()
    b = _render("small", RequestKind.ASSIGN, "medium", 0).static_text()
    assert a != b  # the kitchen is in the static part: a new trial warms a new prefix


def test_the_small_set_shares_its_system_message_across_kinds():
    systems = {_render("small", kind, "easy", 0)[0]["content"] for kind in RequestKind}
    assert len(systems) == 1


# ---------------------------------------------------------- the plan's structure ----

def _text(set_name: str, kind: RequestKind, query_type: int) -> str:
    template = SETS[set_name]().templates[template_name(kind, query_type)]
    return "\n".join(t.template for _, t in template.messages)


def _steps(set_name: str, kind: RequestKind, layout: str, step: int, graph=None) -> Messages:
    situation = trial_situation(kind, layout, step)
    if graph is not None:
        situation = replace(situation, graph=graph)
    return SETS[set_name]().render(kind, build_context(kind, situation))


@pytest.mark.parametrize(("set_name", "kind", "query_type"), CASES)
def test_the_structure_part_follows_the_static_part_and_holds_no_status(set_name, kind,
                                                                        query_type):
    steps = [s for s in range(12) if (1 + s % 3) == query_type or kind != RequestKind.REVISE]
    rendered = [_steps(set_name, kind, "medium", s) for s in steps[:4]]
    structures = {m.structure_text() for m in rendered}
    assert len(structures) == 1, f"{set_name}/{kind.value}: the plan's steps changed"
    structure = structures.pop()
    assert structure.startswith(rendered[0].static_text())
    assert rendered[0].structure >= rendered[0].static
    shows_plan = any(v in _text(set_name, kind, query_type)
                     for v in ("$plan_steps", "$graph_steps", "$plan", "$graph"))
    if shows_plan and kind != RequestKind.GENERATE_GRAPH:
        # The plan's steps are in it, its statuses (which every call changes) are not.
        head = structure[len(rendered[0].static_text()):]
        assert "[0] Get onion" in head, head
        assert not any(w in head for w in (" ready", " waiting", " done", "READY_TO_EXECUTE",
                                           "NOT_READY", "SUCCESS", "assigned to"))


@pytest.mark.parametrize(("set_name", "kind", "query_type"), CASES)
def test_a_status_change_early_in_the_plan_leaves_the_structure_part(set_name, kind,
                                                                    query_type):
    """Today's cheap call: the first subtask done (statuses, the assignee change); the
    text up to the statuses is the same, so a warm call reads only what follows."""
    step = 0 if kind != RequestKind.REVISE else query_type - 1
    s = trial_situation(kind, "easy", step)
    if s.graph is None:
        return
    before = SETS[set_name]().render(kind, build_context(kind, s))
    graph = s.graph.copy()
    first = graph.ready()[0]
    graph.update(first.id, status=Status.SUCCESS)
    after = SETS[set_name]().render(kind, build_context(kind, replace(s, graph=graph)))
    assert after.structure_text() == before.structure_text()
    if "$plan_status" in _text(set_name, kind, query_type):  # the change shows after it
        assert after[-1]["content"] != before[-1]["content"]


@pytest.mark.parametrize("set_name", list(SETS))
def test_a_revision_changes_the_structure_part_not_the_static_one(set_name):
    s = trial_situation(RequestKind.SUGGEST, "easy", 0)
    before = SETS[set_name]().render(RequestKind.SUGGEST, build_context(RequestKind.SUGGEST, s))
    graph = s.graph.copy()
    graph.apply([InsertHandoff(after=0, counter=10, giver="robot", taker="human")])
    after = SETS[set_name]().render(RequestKind.SUGGEST,
                                    build_context(RequestKind.SUGGEST, replace(s, graph=graph)))
    assert after.static_text() == before.static_text()
    assert after.structure_text() != before.structure_text()
    assert "counter" in after.structure_text()[len(after.static_text()):].lower()


@pytest.mark.parametrize(("set_name", "kind", "query_type"), CASES)
def test_the_structure_part_ends_where_the_first_per_call_variable_starts(set_name, kind,
                                                                          query_type):
    ps = SETS[set_name]()
    template = ps.templates[template_name(kind, query_type)]
    steady = STATIC_VARIABLES | STRUCTURE_VARIABLES
    index, head = template.static_split(ps.dynamic_names(steady))
    used = set(head.get_identifiers())
    for _, text in template.messages[:index]:
        used |= set(text.get_identifiers())
    for name in used:
        names = {name} if name in VARIABLES else set(ps.partials[name].get_identifiers())
        assert names <= steady, f"{template.path}: ${name} changes from call to call"
    # And what changes every call comes after it: statuses, chefs, the message.
    rest = "\n".join(t.template for _, t in template.messages[index:])
    for name in ("plan_status", "robot", "human", "message", "open_subtasks", "events"):
        if f"${name}" in _text(set_name, kind, query_type):
            assert f"${name}" in rest, f"{template.path}: ${name} before the plan's steps"


def test_the_status_line_names_every_subtask_once_and_who_is_on_what():
    from hrtml_core.reasoning.prompt_text import parse_plan_line, plan_status

    s = trial_situation(RequestKind.JUDGE, "easy", 2)  # two done, the robot on a get
    plan = [p for p in map(parse_plan_line, s.graph.to_text().splitlines()) if p]
    line = plan_status(plan)
    assert "robot on 0" in line and "\n" not in line
    named = []
    for part in line.split("; "):
        if part.startswith(("robot ", "human ")):
            continue
        for run in part.lstrip("abcdefghijklmnopqrstuvwxyz ").split(", "):
            lo, _, hi = run.partition("-")
            named += list(range(int(lo), int(hi or lo) + 1))
    assert sorted(named) == [n.id for n in s.graph.subtasks]


def test_the_small_sets_revise_templates_share_everything_but_the_call():
    """One text for the three query types (the type is data of the call): a revise call
    continues from the last one's prefix, up to the plan's statuses, whatever its type."""
    heads = {_render("small", RequestKind.REVISE, "easy", step).structure_text()
             for step in range(3)}  # query types 1, 2, 3
    assert len(heads) == 1
