"""Chef motion for one chef, as planners see it (Overcooked-AI's rules).

Kept here, apart from the kitchen, so planners and their conformance checks
need nothing but the layout: a move turns the chef to face its direction and
moves it one cell only onto free floor that is not `avoid` (the other chef,
standing still); "stay" and "interact" do not move.
"""

from __future__ import annotations

from collections.abc import Iterable

from hrtml_core.kitchen.actions import ACTIONS, DIRECTION_OF, Direction, step_cell
from hrtml_core.kitchen.layout import Cell, Layout


def move(
    layout: Layout, cell: Cell, facing: Direction, action: str, avoid: Cell | None = None
) -> tuple[Cell, Direction]:
    """The (cell, facing) after one action."""
    direction = DIRECTION_OF.get(action)
    if direction is None:
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r} (known: {', '.join(ACTIONS)})")
        return cell, facing
    dest = step_cell(cell, direction)
    if dest != avoid and layout.is_free(dest):
        return dest, direction
    return cell, direction


def replay_moves(
    layout: Layout,
    start: Cell,
    facing: Direction,
    actions: Iterable[str],
    avoid: Cell | None = None,
) -> list[tuple[Cell, Direction]]:
    """Every state visited, the start first and the end last."""
    if not layout.is_free(start):
        raise ValueError(f"start {start} is not a free cell of layout {layout.name!r}")
    states = [(start, facing)]
    cell = start
    for action in actions:
        cell, facing = move(layout, cell, facing, action, avoid)
        states.append((cell, facing))
    return states


def faces(layout: Layout, cell: Cell, facing: Direction, target: int) -> bool:
    """Whether a chef on `cell` facing `facing` would interact with position `target`."""
    return step_cell(cell, facing) == layout.position(target).cell
