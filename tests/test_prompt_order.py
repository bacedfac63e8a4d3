"""Every prompt of the default and small sets opens with its static part: rendered
byte-identical on every call of its template in a trial, holding no text that changes."""

from __future__ import annotations

import pytest
from hrtml_prompts import default_prompt_set, small_prompt_set

from hrtml_core.reasoning.context import build_context
from hrtml_core.reasoning.prompts import STATIC_VARIABLES, VARIABLES, Messages, template_name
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
