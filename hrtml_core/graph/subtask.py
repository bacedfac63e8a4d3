"""The subtask: one node of HRT-ML's subtask graph, and the schema LLMs fill in.

A subtask is one interact's worth of work for one chef: *get* an item from a
tile, *put* the held item on a tile, or *operate* a tile (start a pot). HRT-ML
adds temporary subtasks that the human asks for; hrtml also lets those be a
*move* to a floor cell ("get out of the way"), which needs no interact.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from hrtml_core.kitchen.seats import Role

ItemName = Literal["onion", "tomato", "dish", "soup"]


class TaskType(StrEnum):
    GETTING = "GETTING"
    """Pick an item up: from a dispenser, a counter, or (with a dish) a soup from a pot."""
    PUTTING = "PUTTING"
    """Put the held item down: in a pot, on a counter, or a soup on the serving window."""
    OPERATING = "OPERATING"
    """Operate a tile with empty hands: start cooking a pot."""
    MOVING = "MOVING"
    """Walk to a floor cell (temporary subtasks only, e.g. "move out of my way")."""


class Status(StrEnum):
    NOT_READY = "NOT_READY"
    READY_TO_EXECUTE = "READY_TO_EXECUTE"
    EXECUTING = "EXECUTING"
    SUCCESS = "SUCCESS"
    FAILURE = "FAILURE"
    EMERGENCY = "EMERGENCY"
    UNKNOWN = "UNKNOWN"
    """What an LLM proposes; the graph decides the real status from the parents."""


OPEN_STATUSES = frozenset({Status.READY_TO_EXECUTE, Status.EMERGENCY})
"""Statuses of subtasks that a chef may be assigned."""


class Subtask(BaseModel):
    """One node of the subtask graph."""

    model_config = ConfigDict(extra="forbid")

    id: int = Field(ge=0, description="Unique id within the graph.")
    name: str = Field(max_length=80, description='Short description, e.g. "Get onion".')
    task_type: TaskType
    item: ItemName | None = Field(
        default=None,
        description="The item got or put (None for OPERATING and MOVING).",
    )
    targets: list[int] = Field(
        default_factory=list,
        max_length=64,
        description="Position ids where the subtask can be done (any one of them).",
    )
    destination: tuple[int, int] | None = Field(
        default=None, description="The floor cell (x, y) of a MOVING subtask."
    )
    status: Status = Status.UNKNOWN
    notes: str = Field(default="", max_length=200,
                       description="Human preferences or instructions for this subtask.")
    preferred: Role | None = Field(
        default=None, description="Who should do it, when the human said so."
    )
    parents: list[int] = Field(
        default_factory=list, description="Ids of subtasks that must succeed first."
    )
    priority: float = Field(default=0.0, description="Accumulated cost to the sink.")
    running_time: int = Field(default=0, ge=0, description="Ticks spent executing it.")
    assignee: Role | None = Field(default=None, description="Who is executing it now.")
    soup: int = Field(default=0, ge=0,
                      description="Which soup of the trial it belongs to (0 for the first).")

    @property
    def temporary(self) -> bool:
        return self.status == Status.EMERGENCY or self.task_type == TaskType.MOVING

    def short(self) -> str:
        """One line for prompts and logs."""
        where = (f"cell {self.destination}" if self.destination is not None
                 else "positions " + ",".join(map(str, self.targets)))
        extra = f" notes: {self.notes}" if self.notes else ""
        return (f"[{self.id}] {self.name} ({self.task_type.value}, {where}) "
                f"{self.status.value}{extra}")


class SubtaskList(BaseModel):
    """A whole graph as an LLM writes it: the answer to "generate graph"."""

    subtasks: list[Subtask] = Field(max_length=40)
