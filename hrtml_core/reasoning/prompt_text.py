"""The text of each prompt variable, from a request's `Context` (see prompts.VARIABLES)."""

from __future__ import annotations

import json
import re
from functools import cache
from typing import Any

from hrtml_core.reasoning.requests import RESPONSE_MODELS, Context, RequestKind


def compact_schema(model: type) -> str:
    """A response model's JSON schema as one compact line, for prompts.

    Titles, model docstrings and the discriminator mapping are dropped (the
    prompts explain the models; the field descriptions stay). Backends that
    constrain decoding use the full `model_json_schema()`, not this text.
    """
    return _compact_schema(model)


@cache
def _compact_schema(model: type) -> str:
    return json.dumps(_compact(model.model_json_schema()), separators=(",", ":"))


def _compact(node: Any) -> Any:
    if isinstance(node, dict):
        is_model = "properties" in node or "enum" in node
        return {k: _compact(v) for k, v in node.items()
                if not (k == "title" and isinstance(v, str))
                and not (k == "description" and is_model)
                and k != "discriminator"}
    if isinstance(node, list):
        return [_compact(v) for v in node]
    return node


def _chef_line(chef: Any) -> str:
    doing = f"working on subtask {chef.subtask}" if chef.subtask is not None else "no subtask"
    return (f"at {tuple(chef.cell)} facing {chef.facing}, holding {chef.holding}, {doing}")


def _lines(items: list[str], empty: str) -> str:
    return "\n".join(items) if items else empty


def context_variables(kind: RequestKind, context: Context) -> dict[str, str]:
    """The text of every variable in `VARIABLES` for one request."""
    k = context.kitchen
    chefs = {c.role: _chef_line(c) for c in k.chefs}
    graph_lines = context.graph.splitlines()
    open_lines = [compact_line(ln) for ln in graph_lines
                  if ln.strip().startswith("[") and (" READY_TO_EXECUTE" in ln
                                                     or " EMERGENCY" in ln)]
    free = " and ".join(context.free) if context.free else "nobody"
    return {
        "schema": compact_schema(RESPONSE_MODELS[kind]),
        "kind": kind.value,
        "layout": k.layout,
        "tick": str(k.tick),
        "ticks_left": str(k.ticks_left),
        "recipe": k.recipe,
        "positions": "\n".join(k.positions),
        "picture": k.picture,
        "chefs": "\n".join(f"{role}: {line}" for role, line in chefs.items()),
        "robot": chefs.get("robot", "unknown"),
        "human": chefs.get("human", "unknown"),
        "free": free,
        "graph": context.graph or "(no graph yet)",
        "open_subtasks": _lines(open_lines, "(none)"),
        "message": context.message,
        "history": _lines(list(context.history), "(nothing said yet)"),
        "query_type": "" if context.query_type is None else str(context.query_type),
        "events": _lines(list(context.events), "(none)"),
        "places": _lines(list(k.places), "(unknown)"),
        "contents": _lines(list(k.contents), "nothing on the counters, the pots are empty"),
        "plan": _lines([compact_line(ln) for ln in graph_lines
                        if ln.strip().startswith("[")], "(no graph yet)"),
    }


_STATUS_WORDS = {"READY_TO_EXECUTE": "ready", "NOT_READY": "waiting", "SUCCESS": "done",
                 "EXECUTING": "in progress", "EMERGENCY": "urgent", "FAILURE": "failed",
                 "UNKNOWN": "new"}


def compact_line(line: str) -> str:
    """A graph line, short: "[1] Put onion in pot @3,24 waiting, after 0, prefers human"."""
    head, *parts = line.strip().split("; ")
    m = re.match(r"\[(\d+)\] (.*) \((\w+), (?:positions ([\d,]*)|cell (.*?))\) (\w+)"
                 r"(?: notes: (.*))?$", head)
    if m is None:
        return line.strip()
    sid, name, _, where, cell, status, notes = m.groups()
    words = [f"[{sid}] {name} " + (f"@{where}" if where is not None else f"to {cell}")
             + f" {_STATUS_WORDS.get(status, status.lower())}"]
    for part in parts:
        if part.startswith("parents ") and part != "parents -":
            words.append("after " + part[8:])
        elif part.startswith(("prefers ", "assigned to ")):
            words.append(part)
    if notes:
        words.append(f"note: {notes}")
    return ", ".join(words)



__all__ = ["compact_line", "compact_schema", "context_variables"]
