"""HRT-ML's subtask graph: the schema, the DAG, its revisions and the standard recipe graph."""

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.recipes import standard_subtasks
from hrtml_core.graph.revisions import (
    AddEmergency,
    AddSubtask,
    InsertHandoff,
    RemoveSubtask,
    Revision,
    RevisionList,
    SetNotes,
    SetParents,
)
from hrtml_core.graph.subtask import Status, Subtask, SubtaskList, TaskType
from hrtml_core.graph.validation import GraphError, allowed_tiles, validate

__all__ = [
    "AddEmergency", "AddSubtask", "GraphError", "InsertHandoff", "RemoveSubtask", "Revision",
    "RevisionList", "SetNotes", "SetParents", "Status", "Subtask", "SubtaskGraph",
    "SubtaskList", "TaskType", "allowed_tiles", "standard_subtasks", "validate",
]
