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
from hrtml_core.graph.subtask import OPEN_STATUSES, Status, Subtask
from hrtml_core.graph.validation import GraphError
from hrtml_core.reasoning.instructions import cost_from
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


def takeable(s: Situation, who: str, exclude: set[int], *,
             preferences: bool = True) -> list[tuple[Subtask, int]]:
    """The ready subtasks `who` may take now, each with its cost from the chef's cell.

    The Manager's rules of who may take what: not one given to the other chef (or in
    `exclude`), not a temporary subtask asked of the other chef, not one the other chef
    prefers while it is free, only what the chef can do with what it holds and can
    reach, and the robot starts the next soup only while the other chef carries this one.
    The rules backend picks from these; an answer that gives nobody anything while one
    of them exists for a free chef is refused. `preferences=False` keeps the steps the
    other chef prefers while free: the rules backend weighs those against the team's
    progress itself (its deference rule).
    """
    graph = s.graph
    if graph is None:
        return []
    chef = s.state.chefs[s.chef_index(who)]
    other = "human" if who == "robot" else "robot"
    other_task = s.assigned.get(other)
    other_on_current = other_task is not None and other_task in graph and \
        graph.get(other_task).soup == graph.soup
    out = []
    for node in graph.ready():
        if node.id in exclude or node.assignee not in (None, who):
            continue
        if node.soup > graph.soup and not other_on_current and who == "robot":
            continue
        if node.status == Status.EMERGENCY and node.preferred not in (None, who):
            continue
        if preferences and node.preferred not in (None, who) and node.preferred in s.free:
            continue
        if not feasible(node, chef.held, s.layout):
            continue
        cost = cost_from(node, chef.cell, s.costs)
        if cost is not None:
            out.append((node, cost))
    return out


def _check_assignment(answer: AssignmentAnswer, s: Situation) -> list[str]:
    problems: list[str] = []
    if s.graph is None:
        return ["there is no graph"]
    if answer.robot_subtask is None and answer.human_subtask is None:
        taken = s.taken
        for who in s.free:
            options = takeable(s, who, taken)
            if options:
                ids = ", ".join(str(node.id) for node, _ in options[:5])
                problem = (f"the {who} is free and can take ready subtask(s) {ids}: "
                           "assign one instead of nobody")
                return [problem]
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
    ids = answer.finished_subtask_ids
    twice = sorted({i for i in ids if ids.count(i) > 1})
    problems = [f"subtask {i} is listed more than once" for i in twice]
    if s.graph is None:
        return problems
    return problems + [f"subtask {i} does not exist" for i in dict.fromkeys(ids)
                       if i not in s.graph]


def _check_revision(answer: RevisionAnswer, s: Situation) -> list[str]:
    blank = [] if answer.reply.strip() else [("'reply' is empty: say one short sentence "
                                             "back to the human")]
    return blank + _check_revisions(answer.revisions, s)


def _check_suggestion(answer: SuggestionAnswer, s: Situation) -> list[str]:
    said = answer.coordinator_suggestion.strip() or answer.preference_suggestion.strip()
    blank = [] if said else [("the suggestion is empty: say what you suggest in "
                             "'coordinator_suggestion'")]
    return blank + _check_revisions(answer.revisions, s)


CHECKS: dict[RequestKind, Callable[[BaseModel, Situation], list[str]]] = {
    RequestKind.GENERATE_GRAPH: _check_graph,
    RequestKind.CLASSIFY: _check_classification,
    RequestKind.REVISE: _check_revision,
    RequestKind.SUGGEST: _check_suggestion,
    RequestKind.ASSIGN: _check_assignment,
    RequestKind.JUDGE: _check_status,
}


def check_answer(kind: RequestKind, answer: BaseModel, situation: Situation) -> list[str]:
    return CHECKS[kind](answer, situation)


__all__ = ["RevisionAnswer", "SuggestionAnswer", "check_answer"]
