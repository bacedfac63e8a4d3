"""Chef actions and facings, named as in Overcooked-AI's trajectories."""

from __future__ import annotations

from typing import Literal

Action = Literal["up", "down", "left", "right", "stay", "interact"]
ACTIONS: tuple[str, ...] = ("up", "down", "left", "right", "stay", "interact")
MOVES: tuple[str, ...] = ("up", "down", "left", "right")

Direction = tuple[int, int]
UP: Direction = (0, -1)
DOWN: Direction = (0, 1)
LEFT: Direction = (-1, 0)
RIGHT: Direction = (1, 0)
DIRECTIONS: tuple[Direction, ...] = (UP, DOWN, RIGHT, LEFT)
"""Overcooked-AI's order of directions (north, south, east, west)."""

DIRECTION_OF: dict[str, Direction] = {"up": UP, "down": DOWN, "left": LEFT, "right": RIGHT}
ACTION_OF: dict[Direction, str] = {d: a for a, d in DIRECTION_OF.items()}
ARROW: dict[Direction, str] = {UP: "^", DOWN: "v", LEFT: "<", RIGHT: ">"}


def step_cell(cell: tuple[int, int], direction: Direction) -> tuple[int, int]:
    """The neighbouring cell in a direction."""
    return (cell[0] + direction[0], cell[1] + direction[1])
