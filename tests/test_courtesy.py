"""An idle robot steps off the human's way in a corridor, and only when it has nothing to do."""

from __future__ import annotations

from hrtml_plugins.planners.astar import AStarPlanner

from hrtml_core.framework.agent import ASIDE, RobotAgent
from hrtml_core.graph import SubtaskGraph, standard_subtasks
from hrtml_core.kitchen import Chef, Kitchen, KitchenState, Layout, Soup
from hrtml_core.kitchen.layout_files import parse_layout
from hrtml_core.planning.costs import cost_table

# A one-cell corridor from the onions (left) to the serving window (right), with one
# side pocket under (3, 1); the pot is above (3, 1), the dishes below (6, 1).
CORRIDOR = '''name = "corridor"
grid = """
XXXPXXXX
O 1  2 S
XXX XXDX
XXXXXXXX
"""
[chefs]
robot = 1
[[orders]]
ingredients = ["onion", "onion", "onion"]
'''
UP = (0, -1)
POCKET = (3, 2)


def corridor() -> Layout:
    return parse_layout(CORRIDOR, "corridor.toml")


def place(layout: Layout, robot: tuple[int, int], human: tuple[int, int],
          human_held=None, robot_held=None) -> KitchenState:
    chefs = [Chef(human, UP, human_held)] * 2
    chefs[layout.robot] = Chef(robot, UP, robot_held)
    return Kitchen(layout).reset()._replace(chefs=tuple(chefs))


def onions(layout: Layout) -> int:
    return layout.position_at[(0, 1)].id


def play(layout: Layout, agent: RobotAgent, state: KitchenState, ticks: int,
         subtask_id=None, graph=None, other_targets=()) -> list[tuple[int, int]]:
    """The robot's cells over `ticks` ticks, the human standing still."""
    kitchen, cells = Kitchen(layout), []
    for _ in range(ticks):
        action = agent.act(state, graph, subtask_id, other_targets)
        joint = ["stay", "stay"]
        joint[layout.robot] = action
        state = kitchen.step(state, tuple(joint)).state
        cells.append(state.chefs[layout.robot].cell)
    return cells


def test_idle_robot_in_the_corridor_steps_into_the_pocket() -> None:
    """The human at the right end, heading for the onions: the robot leaves its way."""
    layout = corridor()
    agent = RobotAgent(layout, AStarPlanner(), layout.robot)
    state = place(layout, (4, 1), (6, 1))
    cells = play(layout, agent, state, 6, other_targets=(onions(layout),))
    assert cells[-1] == POCKET
    assert agent.executor.goal is not None and agent.executor.goal.label == ASIDE


def test_the_human_s_way_is_read_from_what_it_holds() -> None:
    """No subtask known for the human: an onion in its hands says it goes to the pot."""
    layout = corridor()
    courtesy = RobotAgent(layout, AStarPlanner(), layout.robot).courtesy
    pot = layout.position_at[(3, 0)].id
    state = place(layout, (1, 1), (6, 1), human_held="onion")
    targets = courtesy.human_targets(state, layout.human, ())
    assert targets == {pot: 1}
    cost = courtesy.cell_costs((6, 1), targets)
    assert {c for c, v in cost.items() if v} == {(3, 1), (4, 1), (5, 1)}
    # Its Manager subtask counts double, on top of what its hands say.
    assert courtesy.human_targets(state, layout.human, (onions(layout),)) == \
        {pot: 1, onions(layout): 2}


def test_idle_robot_off_the_way_stays() -> None:
    layout = corridor()
    agent = RobotAgent(layout, AStarPlanner(), layout.robot)
    state = place(layout, POCKET, (6, 1))
    assert set(play(layout, agent, state, 5, other_targets=(onions(layout),))) == {POCKET}


def test_with_a_move_to_make_it_does_not_step_aside() -> None:
    """Given the onions to fetch, it walks on toward them, past the pocket."""
    layout = corridor()
    order = layout.orders[0]
    graph = SubtaskGraph(standard_subtasks(layout, order), layout, order,
                         costs=cost_table(layout))
    get_onion = next(s.id for s in graph.subtasks if s.name == "Get onion")
    agent = RobotAgent(layout, AStarPlanner(), layout.robot)
    state = place(layout, (4, 1), (6, 1))
    cells = play(layout, agent, state, 3, get_onion, graph, (onions(layout),))
    assert POCKET not in cells
    assert cells == [(3, 1), (2, 1), (1, 1)]


def test_waiting_at_a_cooking_pot_it_waits_in_the_pocket() -> None:
    """Its subtask's pot is cooking: it waits in the pocket, not on the human's way."""
    layout = corridor()
    order = layout.orders[0]
    graph = SubtaskGraph(standard_subtasks(layout, order), layout, order,
                         costs=cost_table(layout))
    put = next(s for s in graph.subtasks if s.name == "Put onion in pot")
    agent = RobotAgent(layout, AStarPlanner(), layout.robot)
    state = place(layout, (3, 1), (6, 1), robot_held="onion")
    state = state._replace(objects={(3, 0): Soup(("onion",) * 3, 5, 20)})
    cells = play(layout, agent, state, 6, put.id, graph, (onions(layout),))
    assert cells[-1] == POCKET
