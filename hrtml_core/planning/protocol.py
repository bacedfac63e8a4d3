"""What a planner returns and the interface every planner plugin implements.

A plan takes a chef from a (cell, facing) state to a state where it stands on
a free cell next to a target tile, facing it, so that the next `interact`
acts on the target. The interact itself is not part of the plan or its cost.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from hrtml_core.kitchen.actions import Direction
from hrtml_core.kitchen.layout import Cell, Layout


@dataclass(frozen=True, slots=True)
class Plan:
    """Move actions to reach a target, and where they leave the chef."""

    actions: tuple[str, ...]
    cost: int
    """Number of actions (always `len(actions)`)."""
    end: Cell
    facing: Direction

    def __post_init__(self) -> None:
        if self.cost != len(self.actions):
            raise ValueError(f"plan cost {self.cost} != {len(self.actions)} actions")


@runtime_checkable
class Planner(Protocol):
    """A path planner for one chef, registered by name through `register_planners`.

    `target` is a position id of the layout; `avoid` is the other chef's cell,
    treated as an obstacle (a move into it only turns the chef, as in the
    kitchen when the other chef stays put). `None` means unreachable.
    """

    name: str

    def plan(
        self,
        layout: Layout,
        start: Cell,
        facing: Direction,
        target: int,
        avoid: Cell | None = None,
    ) -> Plan | None: ...

    def cost(
        self,
        layout: Layout,
        start: Cell,
        facing: Direction,
        target: int,
        avoid: Cell | None = None,
    ) -> int | None: ...
