"""Shared test helpers: a deterministic human that follows the Manager, a ready situation."""

from __future__ import annotations

from hrtml_plugins.planners.astar import AStarPlanner

from hrtml_core.framework.agent import RobotAgent
from hrtml_core.framework.humans import HumanView, ScriptedHuman
from hrtml_core.graph import SubtaskGraph, standard_subtasks
from hrtml_core.kitchen import Kitchen, load_layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.reasoning.requests import Situation


class Follower(ScriptedHuman):
    """A scripted human that walks to and does the subtask the Manager suggests."""

    def __init__(self, layout_name: str, **kw) -> None:
        super().__init__(**kw)
        lay = load_layout(layout_name)
        self.agent = RobotAgent(lay, AStarPlanner(), 1 - lay.robot, seed=7)

    def act(self, view: HumanView) -> str:
        sid = view.suggested.id if view.suggested is not None else None
        robot = [s for s in view.graph.subtasks if s.assignee == "robot"] if view.graph else []
        others = tuple(robot[0].targets) if robot else ()
        if view.graph is not None and sid is not None and sid in view.graph and \
                view.graph.get(sid).assignee == "human":
            return self.agent.act(view.state, view.graph, sid, others)
        return self.agent.act(view.state, view.graph, None, others)


def start_situation(layout_name: str = "easy") -> Situation:
    """The start of a trial: the standard graph, both chefs free."""
    layout = load_layout(layout_name)
    order = layout.orders[0]
    return Situation(layout=layout, state=Kitchen(layout).reset(), costs=cost_table(layout),
                     order=order, graph=SubtaskGraph(standard_subtasks(layout, order), layout,
                                                     order),
                     robot=layout.robot, free=("robot", "human"))
