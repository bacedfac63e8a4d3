"""Revisions the Coordinator applies to a subtask graph, as data.

Revisions are pydantic models so that an LLM can propose them (their JSON
schema is part of the revise and suggest prompts) and so that every change
is logged in the same shape. `SubtaskGraph.apply` validates the result and
refuses a revision that would break the graph, with the reason.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from hrtml_core.graph.subtask import Role, Subtask


class _Op(BaseModel):
    model_config = ConfigDict(extra="forbid")


class AddSubtask(_Op):
    """Add a node; `children` get it as an extra parent."""

    op: Literal["add"] = "add"
    subtask: Subtask
    children: list[int] = Field(default_factory=list)


class RemoveSubtask(_Op):
    """Remove a node; its children inherit its parents."""

    op: Literal["remove"] = "remove"
    id: int


class SetParents(_Op):
    """Re-parent a node (fix a wrong dependency)."""

    op: Literal["set_parents"] = "set_parents"
    id: int
    parents: list[int]


class InsertHandoff(_Op):
    """Route an item through a counter: "put it on counter C" + "pick it from counter C".

    `after` is a GETTING node; each child that puts the same item somewhere
    now waits for the pick from the counter instead. `giver` and `taker`
    record who does which side (as preferences on the nodes).
    """

    op: Literal["handoff"] = "handoff"
    after: int
    counter: int = Field(description="Position id of the counter used for the hand-off.")
    giver: Role | None = None
    taker: Role | None = None


class SetNotes(_Op):
    """Record a preference on some nodes (HRT-ML's attribute change)."""

    op: Literal["notes"] = "notes"
    ids: list[int]
    notes: str = Field(max_length=200)
    preferred: Role | None = None


class AddEmergency(_Op):
    """Add a temporary subtask that goes before everything else (status EMERGENCY)."""

    op: Literal["emergency"] = "emergency"
    subtask: Subtask


Revision = Annotated[
    AddSubtask | RemoveSubtask | SetParents | InsertHandoff | SetNotes | AddEmergency,
    Field(discriminator="op"),
]


class RevisionList(BaseModel):
    """Several revisions applied together, all or none."""

    revisions: list[Revision] = Field(default_factory=list, max_length=12)
