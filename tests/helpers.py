"""Shared test helpers: a deterministic human that follows the Manager, a ready situation."""

from __future__ import annotations

from hrtml_plugins.planners.astar import AStarPlanner

from hrtml_core.framework.agent import RobotAgent
from hrtml_core.framework.humans import HumanView, ScriptedHuman
from hrtml_core.graph import SubtaskGraph, standard_subtasks
from hrtml_core.kitchen import Kitchen, load_layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.plugins import HrtmlPluginManager, get_plugin_manager
from hrtml_core.reasoning.requests import Situation

_BUILT_IN: HrtmlPluginManager | None = None


def built_in_pm() -> HrtmlPluginManager:
    """A plugin manager with the built-in plugins only (no entry points), shared by tests."""
    global _BUILT_IN
    if _BUILT_IN is None:
        _BUILT_IN = get_plugin_manager(load_entry_points=False)
    return _BUILT_IN


class Follower(ScriptedHuman):
    """A scripted human that walks to and does the subtask the Manager suggests."""

    def __init__(self, layout_name: str, **kw) -> None:
        super().__init__(**kw)
        lay = load_layout(layout_name)
        self.agent = RobotAgent(lay, AStarPlanner(), lay.seats.human, seed=7)

    def act(self, view: HumanView) -> str:
        # The plan on screen says who is on what: the Manager's pick for the human is the
        # node assigned to "human" (the private `view.suggested` is shown only with an
        # instruction).
        graph = view.graph
        mine = [s for s in graph.subtasks if s.assignee == "human"] if graph else []
        robot = [s for s in graph.subtasks if s.assignee == "robot"] if graph else []
        others = tuple(robot[0].targets) if robot else ()
        return self.agent.act(view.state, graph, mine[0].id if mine else None, others)


def start_situation(layout_name: str = "easy") -> Situation:
    """The start of a trial: the standard graph, both chefs free."""
    layout = load_layout(layout_name)
    order = layout.orders[0]
    return Situation(layout=layout, state=Kitchen(layout).reset(), costs=cost_table(layout),
                     order=order, graph=SubtaskGraph(standard_subtasks(layout, order), layout,
                                                     order),
                     robot=layout.robot, free=("robot", "human"))


def start_view(layout: str):
    """A layout and the human's view at the start of an inactive session on it."""
    from hrtml_plugins.humans import GreedyHuman

    from hrtml_core.framework.session import Session, SessionConfig

    lay = load_layout(layout)
    session = Session(SessionConfig(layout=layout, mode="inactive"), GreedyHuman(lay, 0, 0),
                      pm=built_in_pm())
    session.start()
    return lay, session.human_view()
