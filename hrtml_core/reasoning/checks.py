"""The second validation of every answer: against the game, after pydantic.

An answer can be well-formed and still wrong (an id that does not exist, a
subtask the chef cannot do while holding something). Each check returns the
problems as sentences, which are shown to the model when it is asked again.
"""

from __future__ import annotations

from collections.abc import Callable

from pydantic import BaseModel

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import feasible
from hrtml_core.graph.subtask import OPEN_STATUSES
from hrtml_core.graph.validation import GraphError
from hrtml_core.reasoning.requests import (
    AssignmentAnswer,
    Classification,
    GraphAnswer,
    RequestKind,
    RevisionAnswer,
    Situation,
    StatusAnswer,
    SuggestionAnswer,
)


def _check_graph(answer: GraphAnswer, s: Situation) -> list[str]:
    try:
        SubtaskGraph(answer.subtasks, s.layout, s.order)
    except GraphError as exc:
        return exc.reasons
    return []


def _check_revisions(revisions: list, s: Situation) -> list[str]:
    if s.graph is None:
        return ["there is no graph to revise"]
    try:
        s.graph.copy().apply(list(revisions))
    except GraphError as exc:
        return exc.reasons
    return []


def _check_classification(answer: Classification, s: Situation) -> list[str]:
    if answer.query_type == 0 and not answer.question.strip():
        return ["query type 0 needs a short clarifying question in 'question'"]
    return []


def _check_assignment(answer: AssignmentAnswer, s: Situation) -> list[str]:
    problems: list[str] = []
    if s.graph is None:
        return ["there is no graph"]
    picks = {"robot": answer.robot_subtask, "human": answer.human_subtask}
    if picks["robot"] is not None and picks["robot"] == picks["human"]:
        problems.append("the robot and the human cannot get the same subtask")
    for who, sid in picks.items():
        if sid is None:
            continue
        if sid not in s.graph:
            problems.append(f"subtask {sid} does not exist")
            continue
        node = s.graph.get(sid)
        busy_elsewhere = node.assignee not in (None, who)
        if node.status not in OPEN_STATUSES and node.assignee != who:
            problems.append(f"subtask {sid} is {node.status.value}, not ready")
        elif busy_elsewhere:
            problems.append(f"subtask {sid} is already assigned to the {node.assignee}")
        elif not feasible(node, s.state.chefs[s.chef_index(who)].held, s.layout):
            held = s.state.chefs[s.chef_index(who)].held
            problems.append(f"the {who} cannot do subtask {sid} ({node.name}) while holding "
                            f"{'nothing' if held is None else getattr(held, 'name', held)}")
    return problems


def _check_status(answer: StatusAnswer, s: Situation) -> list[str]:
    if s.graph is None:
        return []
    return [f"subtask {i} does not exist" for i in answer.finished_subtask_ids
            if i not in s.graph]


CHECKS: dict[RequestKind, Callable[[BaseModel, Situation], list[str]]] = {
    RequestKind.GENERATE_GRAPH: _check_graph,
    RequestKind.CLASSIFY: _check_classification,
    RequestKind.REVISE: lambda a, s: _check_revisions(a.revisions, s),
    RequestKind.SUGGEST: lambda a, s: _check_revisions(a.revisions, s),
    RequestKind.ASSIGN: _check_assignment,
    RequestKind.JUDGE: _check_status,
}


def check_answer(kind: RequestKind, answer: BaseModel, situation: Situation) -> list[str]:
    return CHECKS[kind](answer, situation)


__all__ = ["RevisionAnswer", "SuggestionAnswer", "check_answer"]
