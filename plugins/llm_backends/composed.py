"""Ask the model only for its choices; code writes the rest of the answer around them.

A situation schema (``hrtml_core.reasoning.schemas``) fixes most of an answer: keys,
consts, the steps of a graph. Writing that text through the model only conditions its
next choice, and on a laptop CPU every token read costs: the first graph of an order
was ~230 forced tokens for a handful of choices. Free texts (a reply, an instruction,
a suggestion) cost a token each and a small model mostly repeats the prompt's example.

So the ``local`` backend decodes a *choice schema* instead (:func:`choices`): the answer
schema without its consts (kept only where they tell ``anyOf`` branches apart, and a
subtask's ``name`` as context for the choice that follows it) and without its strings.
:func:`compose` then builds the answer from the choices: consts filled in, strings
written by :class:`Texts` from what was chosen (the instruction for the subtask the
human got, a reply saying what changed). Any value the choice schema admits composes
to one the full schema admits (a test checks it), so valid by construction still holds;
a schema with no choice left (``None``) needs no model call at all. A suggestion is asked
as a choice of change first, "none" among them (:func:`suggestion_choices`).
"""

from __future__ import annotations

from typing import Any

from hrtml_core.graph.subtask import TaskType
from hrtml_core.reasoning.instructions import instruction
from hrtml_core.reasoning.requests import RequestKind, Situation
from hrtml_core.reasoning.schemas import SOME_TEXT, Schema, admits, const, obj, one_of

KEEP_AS_CONTEXT = "name"
"""A const property kept in front of a choice in the same object (what is chosen for)."""


def choices(schema: Schema, in_branch: bool = False) -> Schema | None:
    """The part of `schema` the model has to choose; None when nothing is left to choose.

    `in_branch`: an object of an ``anyOf``, whose consts stay (they tell the branches
    apart, and the decoder chooses a branch by them).
    """
    if "const" in schema:
        return None
    if "enum" in schema:
        return schema
    if "anyOf" in schema:
        return {"anyOf": [choices(b, in_branch=True) or b for b in schema["anyOf"]]}
    kind = schema.get("type")
    if kind == "string":
        return None  # written by Texts
    if kind == "object":
        props: dict[str, Schema] = {}
        for key, sub in schema["properties"].items():
            if in_branch and "const" in sub:
                props[key] = sub
                continue
            chosen = choices(sub)
            if chosen is not None:
                props[key] = chosen
        if not props:
            return None
        context = schema["properties"].get(KEEP_AS_CONTEXT)
        if not in_branch and context is not None and "const" in context:
            props = {KEEP_AS_CONTEXT: context, **props}
        return obj(**props)
    if kind == "array":
        if "prefixItems" in schema:
            kept = [c for c in map(choices, schema["prefixItems"]) if c is not None]
            if not kept:
                return None
            return {"type": "array", "prefixItems": kept, "items": False,
                    "minItems": len(kept), "maxItems": len(kept)}
        items = choices(schema["items"])
        if items is None and schema.get("minItems") == schema.get("maxItems"):
            return None
        return {**schema, "items": items if items is not None else schema["items"]}
    raise ValueError(f"schema outside the supported subset: {schema!r}")


CHANGE = "change"
"""The suggestion's first choice: which kind of change, or none (`CHANGES`)."""
CHANGES = {"none": None, "handoff": "handoff", "split": "notes"}
"""The words of that choice and the revision op each stands for ("none": no change)."""


def _change_groups(schema: Schema) -> dict[str, list[Schema]]:
    """The suggestion's revision branches by the change word they fall under."""
    revisions = schema["properties"]["revisions"]
    items = revisions.get("items")
    ops = [] if not isinstance(items, dict) else items.get("anyOf", [items])
    return {word: [b for b in ops if b["properties"]["op"].get("const") == op]
            for word, op in CHANGES.items() if op is not None}


def suggestion_choices(schema: Schema) -> Schema | None:
    """A suggestion as a choice: first the change (``"none"``, ``"handoff"``, ``"split"``,
    those the situation offers), then, for a change, which one. "No change" is then a
    word the model scores against the others, not a closing bracket it rarely picks (it
    proposed a hand-off every time); None when only "none" is offered."""
    branches = [obj(**{CHANGE: const("none")})]
    for word, group in _change_groups(schema).items():
        if group:
            asked = choices(one_of(group))
            branches.append(obj(**{CHANGE: const(word)},
                                **({"revision": asked} if asked is not None else {})))
    return one_of(branches) if len(branches) > 1 else None


def choices_for(kind: RequestKind, schema: Schema) -> Schema | None:
    """What the model chooses for an answer of `kind` (see `choices`; a suggestion is
    asked as `suggestion_choices`)."""
    return suggestion_choices(schema) if kind == RequestKind.SUGGEST else choices(schema)


def compose_for(kind: RequestKind, schema: Schema, chosen: Any, texts: Texts) -> Any:
    """The full answer of `kind` from a value of ``choices_for(kind, schema)``."""
    if kind != RequestKind.SUGGEST:
        return compose(schema, chosen, texts)
    chosen = chosen if isinstance(chosen, dict) else {}
    group = _change_groups(schema).get(chosen.get(CHANGE, "none"), [])
    value: dict[str, Any] = {
        "revisions": [compose(one_of(group), chosen.get("revision"), texts)] if group else []}
    props = schema["properties"]
    for key, sub in props.items():
        if key not in value:
            value[key] = _fit(texts(key, value), sub)
    return {key: value[key] for key in props}


def compose(schema: Schema, chosen: Any, texts: Texts) -> Any:
    """The full answer for `schema` from the model's `chosen` value (of ``choices``)."""
    if "const" in schema:
        return schema["const"]
    if "enum" in schema:
        return chosen
    if "anyOf" in schema:
        for branch in schema["anyOf"]:
            if admits(choices(branch, in_branch=True) or branch, chosen):
                return compose(branch, chosen, texts)
        raise ValueError("the choice fits no branch of the schema")
    kind = schema.get("type")
    if kind == "string":
        raise ValueError("a string is written by compose_object")
    if kind == "object":
        return _compose_object(schema, chosen if isinstance(chosen, dict) else {}, texts)
    if "prefixItems" in schema:
        picked = iter(chosen or [])
        return [compose(sub, next(picked) if choices(sub) is not None else None, texts)
                for sub in schema["prefixItems"]]
    items = schema["items"]
    if chosen is None:  # a fixed number of items with nothing to choose
        return [compose(items, None, texts) for _ in range(schema.get("minItems", 0))]
    return [compose(items, c, texts) for c in chosen]


def _compose_object(schema: Schema, chosen: dict[str, Any], texts: Texts) -> dict[str, Any]:
    props = schema["properties"]
    value: dict[str, Any] = {}
    for key, sub in props.items():
        if sub.get("type") != "string" or "const" in sub:
            value[key] = compose(sub, chosen.get(key), texts)
    for key, sub in props.items():
        if key not in value:
            value[key] = _fit(texts(key, value), sub)
    return {key: value[key] for key in props}


def _fit(text: str, schema: Schema) -> str:
    """`text` within the string schema: cut at a word before ``maxLength``, never blank
    where the schema asks for some text."""
    most = schema.get("maxLength", 10**9)
    if len(text) > most:
        cut = text[:most]
        text = cut.rsplit(" ", 1)[0] if " " in cut.strip() else cut
    if schema.get("pattern") == SOME_TEXT and not text.strip():
        text = "Could you say that again?"[:most]
    return text


class Texts:
    """The strings of an answer, written from what the model chose (and the situation)."""

    def __init__(self, kind: RequestKind, situation: Situation) -> None:
        self.kind = kind
        self.s = situation

    def __call__(self, key: str, value: dict[str, Any]) -> str:
        write = getattr(self, f"_{key}", None)
        return write(value) if write is not None else ""

    # ------------------------------------------------------------ words --
    def _subtask(self, sid: Any) -> Any:
        graph = self.s.graph
        return graph.get(sid) if graph is not None and isinstance(sid, int) \
            and sid in graph else None

    def _label(self, sid: Any) -> str:
        node = self._subtask(sid)
        return f"'{node.name}'" if node is not None else f"subtask {sid}"

    def _item_after(self, sid: Any) -> str:
        node = self._subtask(sid)
        return (node.item if node is not None and node.item else "items") + "s"

    # ----------------------------------------------------------- fields --
    def _instruction(self, value: dict[str, Any]) -> str:
        node = self._subtask(value.get("human_subtask"))
        if node is None:
            return ""
        cell = self.s.state.chefs[self.s.human].cell
        return instruction(node, self.s.layout, cell, self.s.costs)

    def _question(self, value: dict[str, Any]) -> str:
        return "Should I change the plan for good, or do something right now?"

    def _name(self, value: dict[str, Any]) -> str:
        kind, item = value.get("task_type"), value.get("item")
        if kind == TaskType.MOVING.value:
            return "Move aside"
        if kind == TaskType.OPERATING.value:
            return "Start cooking"
        verb = "Get" if kind == TaskType.GETTING.value else "Put"
        return f"{verb} {item}" if item else verb

    def _notes(self, value: dict[str, Any]) -> str:
        said = self.s.message.strip()
        if said:
            return f"asked: {said}"
        who = value.get("preferred")
        return f"suggested for the {who}" if who else ""

    def _reply(self, value: dict[str, Any]) -> str:
        revisions = value.get("revisions") or []
        if not revisions:
            return "Okay, I will keep the current plan."
        return " ".join(self._said(r) for r in revisions[:2])

    def _said(self, rev: dict[str, Any]) -> str:
        op = rev.get("op")
        if op == "handoff":
            item = self._item_after(rev.get("after"))
            if rev.get("giver") == "robot":
                return f"I will leave the {item} on counter {rev.get('counter')} for you."
            return f"Leave the {item} on counter {rev.get('counter')} and I will take them."
        if op == "notes":
            names = ", ".join(self._label(i) for i in rev.get("ids", []))
            return f"Okay, {names} for the {rev.get('preferred')}."
        if op == "emergency":
            sub = rev.get("subtask") or {}
            if sub.get("task_type") == TaskType.MOVING.value:
                return "Sure, I am moving out of the way."
            return f"Sure, I will {str(sub.get('name', 'do it')).lower()} now."
        if op == "add":
            return f"I added '{(rev.get('subtask') or {}).get('name', 'a step')}' to the plan."
        if op == "remove":
            return f"I removed {self._label(rev.get('id'))} from the plan."
        if op == "set_parents":
            return f"I changed what {self._label(rev.get('id'))} waits for."
        return "Okay."

    def _coordinator_suggestion(self, value: dict[str, Any]) -> str:
        for rev in value.get("revisions") or []:
            if rev.get("op") == "handoff":
                return self._said(rev).replace("I will leave", "I could leave").replace(
                    "Leave the", "You could leave the")
        if value.get("revisions"):  # a split of the work, no hand-off
            return "Our ways are short already; nothing needs passing over a counter."
        return "Our ways are short already; let's keep the current plan."

    def _preference_suggestion(self, value: dict[str, Any]) -> str:
        for rev in value.get("revisions") or []:
            if rev.get("op") == "notes":
                names = ", ".join(self._label(i) for i in rev.get("ids", []))
                return f"How about {names} for the {rev.get('preferred')}?"
        return "" if not value.get("revisions") else "Shall we keep the current split of the work?"


__all__ = ["CHANGE", "CHANGES", "Texts", "choices", "choices_for", "compose", "compose_for",
           "suggestion_choices"]
