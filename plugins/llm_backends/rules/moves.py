"""Revising for query type 3, moves: walk to a named cell, or step out of the human's way."""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.meaning import Understanding
from hrtml_plugins.llm_backends.rules.temporary import emergency
from hrtml_plugins.llm_backends.rules.work import Work

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.subtask import TaskType
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.layout import Cell
from hrtml_core.reasoning.requests import Situation


def move(u: Understanding, w: Work) -> str:
    cell = u.cell
    if cell is None or not w.layout.is_free(cell):
        return "I can't stand there. Which floor cell should I go to?"
    if cell == w.cell_of("robot"):
        return f"I'm already at {cell}."
    emergency(w, f"Move to {cell}", TaskType.MOVING, destination=cell,
              note=f"the robot walks to {cell}, as the human asked")
    extra = " (you are standing there now)" if cell == w.cell_of("human") else ""
    return f"Okay, I'll move to {cell}{extra}."


def make_way_cell(situation: Situation) -> Cell | None:
    """Where the robot steps to when asked to get out of the way (None: nowhere to go).

    The choice: among the free cells the robot can reach (not its own, not the
    human's), prefer, in this order, one that is on none of the human's
    shortest paths to its next targets (each target's nearest working cell), one that is not a critical cell (where
    standing would cut the kitchen in two), one not right next to the human;
    then the nearest for the robot, then the farthest from the human. The
    human's next targets are its assigned subtask's, else those of the ready
    subtasks the robot is not preferred for, else every station.
    """
    graph = situation.graph
    if graph is None:
        graph = SubtaskGraph([], situation.layout, None)
    return _make_way_cell(Work(situation, graph))


def _make_way_cell(w: Work) -> Cell | None:
    costs, layout = w.costs, w.layout
    robot, human = w.cell_of("robot"), w.cell_of("human")
    on_path: set[Cell] = {human}
    goals = [g for cells in _human_goal_cells(w) for g in _nearest(human, cells, w)]
    for goal in goals:
        total = costs.distance(human, goal)
        for c in layout.free_cells:
            a, b = costs.distance(human, c), costs.distance(goal, c)  # one search per goal
            if a is not None and b is not None and total is not None and a + b == total:
                on_path.add(c)
    critical = set(critical_cells(layout))
    options = [c for c in layout.free_cells if c not in (robot, human)
               and costs.distance(robot, c) is not None]
    if not options:
        return None

    def score(c: Cell) -> tuple:
        adjacent = abs(c[0] - human[0]) + abs(c[1] - human[1]) <= 1
        away = costs.distance(human, c)
        return (c in on_path, c in critical, adjacent, costs.distance(robot, c),
                -(away if away is not None else 99), c)

    return min(options, key=score)


def _human_goal_cells(w: Work) -> list[list[Cell]]:
    """For each position the human may head for next, the cells it works it from."""
    graph = w.graph
    targets: list[int] = []
    assigned = w.s.assigned.get("human") if w.s.assigned else None
    if assigned is not None and assigned in graph:
        targets = list(graph.get(assigned).targets)
    if not targets:
        targets = [t for s in graph.ready() if s.preferred != "robot" and not s.temporary
                   for t in s.targets]
    if not targets:
        targets = [p.id for p in w.layout.positions if not p.is_counter]
    return [[cell for cell, _ in w.costs.goal_states(t)] for t in dict.fromkeys(targets)]


def _nearest(start: Cell, cells: list[Cell], w: Work) -> list[Cell]:
    """The cells among `cells` at the least walking distance from `start`."""
    dists = [(w.costs.distance(start, c), c) for c in cells]
    known = [(d, c) for d, c in dists if d is not None]
    if not known:
        return []
    best = min(d for d, _ in known)
    return [c for d, c in known if d == best]


def make_way(u: Understanding, w: Work) -> str:
    cell = _make_way_cell(w)
    if cell is None:
        return "Sorry, I have nowhere to go from here."
    emergency(w, f"Move out of the way to {cell}", TaskType.MOVING, destination=cell,
              note="the robot steps out of the human's way")
    return f"Sorry! Moving out of your way, to {cell}."
