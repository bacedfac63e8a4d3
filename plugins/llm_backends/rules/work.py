"""The working state of one revision: the graph, the revisions so far, the kitchen they are for.

Shared by the builders of each query type (preferences.py, handoffs.py,
moves.py, temporary.py), with the few questions several of them ask.
"""

from __future__ import annotations

from collections.abc import Iterable

from hrtml_plugins.llm_backends.rules.scene import Scene

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.revisions import Revision
from hrtml_core.graph.subtask import Role, Status, Subtask
from hrtml_core.kitchen.layout import Position, Tile
from hrtml_core.kitchen.state import Soup, item_name
from hrtml_core.reasoning.requests import Situation


class Work(Scene):
    """The graph being revised, the revisions so far and the kitchen they are for."""

    def __init__(self, situation: Situation, graph: SubtaskGraph) -> None:
        super().__init__(situation.layout, situation.state, situation.robot, situation.costs)
        self.s = situation
        self.graph = graph
        self.revisions: list[Revision] = []
        self.next_id = graph.next_id()
        self.holding = self.held("robot")
        """What the robot will hold after the temporary subtasks added so far."""

    def take_id(self, n: int = 1) -> int:
        first = self.next_id
        self.next_id += n
        return first

    def tiles(self, s: Subtask) -> set[Tile]:
        return {self.layout.positions[t].tile for t in s.targets}

    def on_counters(self, s: Subtask) -> bool:
        """Whether a subtask is done at counters only (a hand-off's side)."""
        return bool(s.targets) and all(self.layout.positions[t].is_counter for t in s.targets)

    def pots(self) -> list[tuple[int, Soup | None]]:
        return [(p.id, self.s.state.objects.get(p.cell))  # type: ignore[misc]
                for p in self.layout.pots]

    def counters_holding(self, item: str) -> list[int]:
        return [p.id for p in self.layout.counters
                if item_name(self.s.state.objects.get(p.cell)) == item]


def ids(positions: Iterable[Position]) -> list[int]:
    """The ids of these positions, in their order (`ids(layout.counters)`)."""
    return [p.id for p in positions]


def is_open(s: Subtask) -> bool:
    """Not done and not temporary: a subtask a preference or a hand-off may change."""
    return s.status != Status.SUCCESS and not s.temporary


def counter_near(w: Work, who: Role, exclude: Iterable[int] = ()) -> int | None:
    """The empty counter nearest to a chef that both chefs can reach."""
    skip = set(exclude)
    options = [pid for pid in ids(w.layout.counters) if pid not in skip and not w.occupied(pid)
               and w.both_reach(pid)]
    if not options:
        return None
    return min(options, key=lambda p: (w.reach(who, p), w.reach("robot", p), p))
