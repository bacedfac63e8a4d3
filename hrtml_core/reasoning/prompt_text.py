"""The text of each prompt variable, from a request's `Context` (see prompts.VARIABLES)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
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
    plan = _plan(context.graph)
    open_lines = [p.compact() for p in plan if p.status in ("READY_TO_EXECUTE", "EMERGENCY")]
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
        "plan": _lines([p.compact() for p in plan], "(no graph yet)"),
        "plan_steps": _lines([p.steps_line() for p in plan], "(no graph yet)"),
        "plan_status": plan_status(plan),
        "graph_steps": graph_steps(context.graph) if context.graph else "(no graph yet)",
    }


_STATUS_WORDS = {"READY_TO_EXECUTE": "ready", "NOT_READY": "waiting", "SUCCESS": "done",
                 "EXECUTING": "in progress", "EMERGENCY": "urgent", "FAILURE": "failed",
                 "UNKNOWN": "new"}
_STATUS_ORDER = ("urgent", "in progress", "ready", "waiting", "done", "failed", "new")
"""The order of the status line: what can be done first, what is over last."""

_HEAD = re.compile(r"\[(\d+)\] (.*) \((\w+), (?:positions ([\d,]*)|cell (.*?))\) (\w+)"
                   r"(?: notes: (.*))?$")


@dataclass(frozen=True)
class PlanLine:
    """One subtask line of `SubtaskGraph.to_text`, taken apart: what changes only with a
    revision (id, name, where, parents, notes, preference) and what changes as the game
    goes (status, assignee)."""

    sid: int
    name: str
    task_type: str
    where: str
    """``@3,24`` (positions) or ``to (1, 2)`` (a move's cell)."""
    status: str
    notes: str
    parents: str
    """``0,1`` or ``-``."""
    priority: str
    prefers: str
    assignee: str

    @property
    def status_word(self) -> str:
        return _STATUS_WORDS.get(self.status, self.status.lower())

    def steps_line(self) -> str:
        """The line without status or assignee: "[1] Put onion in pot @3,24, after 0"."""
        return self._line(now=False)

    def compact(self) -> str:
        """The line with its status and assignee: "[1] Put onion in pot @3,24 waiting,
        after 0, prefers human"."""
        return self._line(now=True)

    def _line(self, now: bool) -> str:
        status = f" {self.status_word}" if now else ""
        words = [f"[{self.sid}] {self.name} {self.where}{status}"]
        if self.parents != "-":
            words.append(f"after {self.parents}")
        if self.prefers:
            words.append(f"prefers {self.prefers}")
        if now and self.assignee:
            words.append(f"assigned to {self.assignee}")
        if self.notes:
            words.append(f"note: {self.notes}")
        return ", ".join(words)

    def graph_line(self) -> str:
        """The `to_text` line without status or assignee (the default set's plan)."""
        where = (f"positions {self.where[1:]}" if self.where.startswith("@")
                 else f"cell {self.where[3:]}")
        notes = f" notes: {self.notes}" if self.notes else ""
        prefers = f"; prefers {self.prefers}" if self.prefers else ""
        return (f"  [{self.sid}] {self.name} ({self.task_type}, {where}){notes}; parents "
                f"{self.parents}; priority {self.priority}{prefers}")


def parse_plan_line(line: str) -> PlanLine | None:
    """A `SubtaskGraph.to_text` subtask line taken apart (None: not a subtask line).

    The head ends at ``; parents`` (notes may hold "; "), the fields after it are
    ``parents``, ``priority``, ``prefers`` and ``assigned to``.
    """
    head, sep, tail = line.strip().partition("; parents ")
    m = _HEAD.match(head)
    if m is None or not sep:
        return None
    sid, name, task_type, where, cell, status, notes = m.groups()
    parts = ("parents " + tail).split("; ")
    field = {p.split(" ", 1)[0]: p.split(" ", 1)[1] if " " in p else "" for p in parts}
    assignee = next((p[len("assigned to "):] for p in parts if p.startswith("assigned to ")),
                    "")
    return PlanLine(sid=int(sid), name=name, task_type=task_type,
                    where=f"@{where}" if where is not None else f"to {cell}", status=status,
                    notes=notes or "", parents=field.get("parents", "-"),
                    priority=field.get("priority", "0"), prefers=field.get("prefers", ""),
                    assignee=assignee)


def _plan(graph: str) -> list[PlanLine]:
    return [p for p in map(parse_plan_line, graph.splitlines()) if p is not None]


def _ids(ids: list[int]) -> str:
    """Ids as short as they go: "0, 3-6, 9"."""
    runs: list[list[int]] = []
    for i in sorted(ids):
        if runs and i == runs[-1][-1] + 1:
            runs[-1].append(i)
        else:
            runs.append([i])
    return ", ".join(str(r[0]) if len(r) == 1 else f"{r[0]}-{r[-1]}" if len(r) > 2
                     else f"{r[0]}, {r[1]}" for r in runs)


def plan_status(plan: list[PlanLine]) -> str:
    """Where the plan stands, one short line: "ready 1, 2; waiting 3-9; done 0; robot
    on 2". What changes from call to call, kept apart from the plan's steps."""
    if not plan:
        return "(no graph yet)"
    by: dict[str, list[int]] = {}
    for p in plan:
        by.setdefault(p.status_word, []).append(p.sid)
    order = [*_STATUS_ORDER, *sorted(set(by) - set(_STATUS_ORDER))]
    words = [f"{w} {_ids(by[w])}" for w in order if w in by]
    words += [f"{who} on {_ids([p.sid for p in plan if p.assignee == who])}"
              for who in ("robot", "human") if any(p.assignee == who for p in plan)]
    return "; ".join(words)


def graph_steps(graph: str) -> str:
    """`SubtaskGraph.to_text` without statuses and assignees: its head, a line per
    subtask, the edge costs. It changes only with a revision (or a new graph)."""
    lines = []
    for line in graph.splitlines():
        parsed = parse_plan_line(line)
        lines.append(parsed.graph_line() if parsed is not None else line)
    return "\n".join(lines) or "(no graph yet)"


def compact_line(line: str) -> str:
    """A graph line, short: "[1] Put onion in pot @3,24 waiting, after 0, prefers human"."""
    parsed = parse_plan_line(line)
    return parsed.compact() if parsed is not None else line.strip()


__all__ = ["PlanLine", "compact_line", "compact_schema", "context_variables", "graph_steps",
           "parse_plan_line", "plan_status"]
