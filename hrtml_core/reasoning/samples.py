"""Sample requests: a layout's start state with the standard graph, one situation per kind.

Used by ``hrtml prompts show``, ``hrtml llm check``, the LLM benchmark and the tests,
so each of them looks at the same, realistic requests.
"""

from __future__ import annotations

from dataclasses import replace

from hrtml_core.graph import SubtaskGraph, standard_subtasks
from hrtml_core.graph.subtask import Status
from hrtml_core.kitchen import Event, EventKind, Kitchen, load_layout
from hrtml_core.kitchen.layout import Layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.reasoning.requests import RequestKind, Situation

SAMPLE_MESSAGES: dict[int, str] = {
    1: "Put the onions on the counter between us and I will carry them to the pot.",
    2: "I like doing the dishes, leave the dishes and serving to me.",
    3: "Move out of my way, please.",
}
"""A human message per query type, used for classify and revise samples."""


def base_situation(layout: str | Layout = "easy") -> Situation:
    """The layout's start state, its first order and the standard graph; both chefs free."""
    lay = load_layout(layout) if isinstance(layout, str) else layout
    order = lay.orders[0]
    costs = cost_table(lay)
    graph = SubtaskGraph(standard_subtasks(lay, order), lay, order, costs=costs)
    return Situation(layout=lay, state=Kitchen(lay).reset(), costs=costs, order=order,
                     graph=graph, robot=lay.robot, free=("robot", "human"))


def sample_situation(kind: RequestKind, layout: str | Layout = "easy",
                     query_type: int = 1) -> Situation:
    """A plausible situation for a request of `kind` on `layout`.

    Classify and revise carry the sample message of `query_type`; judge comes
    right after the robot picked an onion for the subtask it was assigned.
    """
    s = base_situation(layout)
    if kind == RequestKind.GENERATE_GRAPH:
        return replace(s, graph=None)
    if kind in (RequestKind.CLASSIFY, RequestKind.REVISE):
        message = SAMPLE_MESSAGES.get(query_type, SAMPLE_MESSAGES[1])
        return replace(s, message=message, history=[f"human: {message}"],
                       query_type=query_type if kind == RequestKind.REVISE else None)
    if kind == RequestKind.JUDGE:
        return _robot_picked_an_onion(s)
    return s


def _robot_picked_an_onion(s: Situation) -> Situation:
    graph = s.graph
    assert graph is not None
    get_onion = next(t for t in graph.ready() if t.item == "onion")
    graph.update(get_onion.id, status=Status.EXECUTING, assignee="robot")
    chefs = list(s.state.chefs)
    chefs[s.robot] = chefs[s.robot]._replace(held="onion")
    dispenser = min(get_onion.targets)
    return replace(s, assigned={"robot": get_onion.id, "human": None}, free=("human",),
                   previous=s.state, state=s.state._replace(chefs=tuple(chefs)),
                   events=[Event(s.state.timestep, EventKind.PICKED, s.robot, dispenser,
                                 "onion")])


def trial_situation(kind: RequestKind, layout: str | Layout, step: int) -> Situation:
    """The `step`-th of a series of situations of one trial, all different: the sample of
    `kind` with the first `step % 4` ready subtasks done, the human on another floor cell
    and, for classify and revise, the sample message of query type ``1 + step % 3``.

    What the benchmarks and the prompt-order tests call with: the layout stays, the state,
    the graph and the message change, as they do from call to call in a trial.
    """
    s = sample_situation(kind, layout, query_type=1 + step % 3)
    graph = s.graph
    if graph is not None:
        for _ in range(step % 4):
            ready = [t for t in graph.ready() if t.id not in s.assigned.values()]
            if ready:
                graph.mark(ready[0].id, Status.SUCCESS)
    cells = [c for c in s.layout.free_cells
             if c not in {chef.cell for chef in s.state.chefs}]
    chefs = list(s.state.chefs)
    if cells:
        chefs[s.human] = chefs[s.human]._replace(cell=cells[step % len(cells)])
    return replace(s, state=s.state._replace(chefs=tuple(chefs), timestep=step * 7))


__all__ = ["SAMPLE_MESSAGES", "base_situation", "sample_situation", "trial_situation"]
