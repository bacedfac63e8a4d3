"""What a simulated person reads on screen: an instruction's words, and what they cost.

A person at the browser sees the robot's instruction as a sentence ("Please get
an onion from the onion dispenser at (0, 2)."), not the Manager's subtask id. The
models here read the sentence as a person would: the verb, the item and the
place, then look for that step on the plan on screen (`find_step`). A wrong or
garbled instruction therefore leads them wrong, as it would a person.

Reading and typing take time: `words` counts what there is to read.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.subtask import OPEN_STATUSES, Status, Subtask, TaskType
from hrtml_core.kitchen.layout import Layout

_CELL = re.compile(r"\((\d+),\s*(\d+)\)")
_ITEMS = ("onion", "tomato", "dish", "soup")


@dataclass(frozen=True)
class Intent:
    """An instruction as read: what to do, with which item, where (a cell on the map)."""

    task_type: TaskType
    item: str | None
    cell: tuple[int, int] | None


def words(text: str) -> int:
    return len(text.split())


def read_instruction(text: str) -> Intent | None:
    """The step an instruction asks for, or None when the sentence is not one."""
    lower = text.lower()
    found = _CELL.search(lower)
    cell = (int(found.group(1)), int(found.group(2))) if found else None
    item = next((i for i in _ITEMS if re.search(rf"\b{i}", lower)), None)
    if "move to" in lower:
        return Intent(TaskType.MOVING, None, cell)
    if "start cooking" in lower:
        return Intent(TaskType.OPERATING, None, cell)
    if lower.startswith(("please get", "please take")):
        return Intent(TaskType.GETTING, "soup" if "take the soup" in lower else item, cell)
    if lower.startswith(("please put", "please serve")):
        return Intent(TaskType.PUTTING, "soup" if "serve" in lower else item, cell)
    return None


def _matches(s: Subtask, intent: Intent, layout: Layout) -> bool:
    if s.task_type != intent.task_type:
        return False
    if intent.task_type == TaskType.MOVING:
        return s.destination is not None and tuple(s.destination) == intent.cell
    if intent.item is not None and s.item != intent.item:
        return False
    if intent.cell is None:
        return True
    return any(layout.position(t).cell == intent.cell for t in s.targets)


def find_step(intent: Intent, graph: SubtaskGraph | None, layout: Layout) -> Subtask | None:
    """The open step on the plan that the instruction describes (the human's, if marked)."""
    if graph is None:
        return None
    options = [s for s in graph.subtasks if _matches(s, intent, layout)
               and (s.status in OPEN_STATUSES
                    or (s.status == Status.EXECUTING and s.assignee == "human"))
               and s.assignee != "robot"]
    if not options:
        return None
    return min(options, key=lambda s: (s.assignee != "human", s.soup, s.id))
