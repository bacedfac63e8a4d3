"""An idle robot holding an item: it keeps what the plan will want unless its hands are
needed for work that can go on, so it never churns an item down and up again."""

from __future__ import annotations

import pytest
from hrtml_plugins.planners import AStarPlanner

from hrtml_core.framework.agent import STRAY_WAIT, RobotAgent
from hrtml_core.graph import AddSubtask, SetParents, Status, Subtask, SubtaskGraph, TaskType
from hrtml_core.graph.recipes import standard_subtasks
from hrtml_core.kitchen import Kitchen, load_layout
from hrtml_core.planning.costs import cost_table


def holding_a_tomato_for_later(onion_work_can_go_on: bool):
    """hard's plan with the tomato fetched, its put waiting for an onion's put."""
    layout = load_layout("hard")
    order = layout.orders[0]
    graph = SubtaskGraph(standard_subtasks(layout, order), layout, order,
                         costs=cost_table(layout))
    by_name = {}
    for s in graph.subtasks:
        by_name.setdefault(s.name, []).append(s)
    get_tomato, put_tomato = by_name["Get tomato"][0], by_name["Put tomato in pot"][0]
    first_onion_put = by_name["Put onion in pot"][0]
    graph.apply(SetParents(id=put_tomato.id, parents=[get_tomato.id, first_onion_put.id]))
    if not onion_work_can_go_on:  # the onions' puts wait too (as for a busy pot)
        wait = Subtask(id=graph.next_id(), name="Get dish", task_type=TaskType.GETTING,
                       item="dish", targets=[layout.positions_of("D")[0].id])
        graph.apply(AddSubtask(subtask=wait,
                               children=[p.id for p in by_name["Put onion in pot"]]))
    graph.get(get_tomato.id).status = Status.SUCCESS
    state = Kitchen(layout).reset()
    chefs = list(state.chefs)
    chefs[layout.robot] = chefs[layout.robot]._replace(held="tomato")
    return layout, graph, state._replace(chefs=tuple(chefs))


@pytest.mark.parametrize("can_go_on", [True, False])
def test_a_held_item_is_put_down_only_for_work_that_can_go_on(can_go_on: bool) -> None:
    layout, graph, state = holding_a_tomato_for_later(can_go_on)
    agent = RobotAgent(layout, AStarPlanner(), layout.robot, seed=0)
    labels = []
    for _ in range(STRAY_WAIT + 3):
        agent.act(state, graph, None)
        labels.append(agent.executor.goal.label if agent.executor.goal else None)
    assert ("put down a stray item" in labels) is can_go_on, labels


def test_working_resets_the_idle_count() -> None:
    """Ticks spent on an assignment are not idle ticks holding the item."""
    layout, graph, state = holding_a_tomato_for_later(True)
    agent = RobotAgent(layout, AStarPlanner(), layout.robot, seed=0)
    for _ in range(STRAY_WAIT + 3):
        agent.act(state, graph, None)
    onion = next(s for s in graph.ready() if s.item == "onion")
    agent.act(state, graph, onion.id)
    agent.act(state, graph, None)
    assert agent.executor.goal is None or agent.executor.goal.label != "put down a stray item"
