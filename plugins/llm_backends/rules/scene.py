"""The kitchen a message is read in, and the questions about it both reading and revising ask.

Where each chef stands, what it holds, whether a position is occupied, what
it costs a chef to work there: `understand` asks these of the layout and the
state it was given, `revise` of the situation it revises for (`Work`).
"""

from __future__ import annotations

from dataclasses import dataclass

from hrtml_core.graph.subtask import Role
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import KitchenState, item_name
from hrtml_core.planning.costs import CostTable


def other(who: Role) -> Role:
    return "human" if who == "robot" else "robot"


@dataclass
class Scene:
    """The kitchen a message is read in."""

    layout: Layout
    state: KitchenState | None
    robot: int
    costs: CostTable

    @property
    def human(self) -> int:
        return self.layout.seats.human

    def cell_of(self, who: Role) -> Cell:
        index = self.robot if who == "robot" else self.human
        if self.state is not None:
            return self.state.chefs[index].cell
        return self.layout.starts[index]

    def held(self, who: Role) -> str | None:
        if self.state is None:
            return None
        index = self.robot if who == "robot" else self.human
        return item_name(self.state.chefs[index].held)

    def occupied(self, pid: int) -> bool:
        """Whether something lies on the position (counters only hold one item)."""
        if self.state is None:
            return False
        return self.layout.positions[pid].cell in self.state.objects

    def reach(self, who: Role, pid: int) -> int | None:
        return self.costs.cell_cost(self.cell_of(who), pid)

    def both_reach(self, pid: int) -> bool:
        return self.reach("robot", pid) is not None and self.reach("human", pid) is not None

    def ingredients(self) -> list[str]:
        """The ingredients of the first order (else those the kitchen has), in recipe order."""
        order = self.layout.orders[0] if self.layout.orders else None
        if order is not None:
            return list(dict.fromkeys(order.ingredients))
        return sorted(self.layout.ingredients_available)

    def cell_text(self, pid: int | None) -> str:
        """"(x, y)" of a position ("?" for None)."""
        if pid is None:
            return "?"
        p = self.layout.positions[pid]
        return f"({p.x}, {p.y})"
