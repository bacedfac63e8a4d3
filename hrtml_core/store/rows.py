"""What the store hands back: trials, ticks and the records of each tick, as read.

Going in, a tick's records are the framework's rows (`EventRow`,
`MessageRow`, ... in `hrtml_core.framework.records`); coming out they are
the same models plus where they belong (`id`, `trial_id`, `tick`).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from hrtml_core.framework.records import (
    AssignmentRow,
    CallRow,
    EventRow,
    MessageRow,
    ModeSwitchRow,
    RecordModel,
    RevisionRow,
    TrialInfo,
)

TrialStatus = Literal["running", "finished", "crashed", "aborted", "abandoned"]

MetricValue = int | float | str | None
"""A survey answer or a per-trial metric: a number, text or nothing."""


class TrialRow(RecordModel):
    """A trial as stored; `settings` is the whole `TrialInfo` it was started with."""

    _json = ("settings",)
    id: int
    created_at: datetime
    layout: str
    mode: str
    backend: str
    planner: str
    human: str
    seed: int
    participant: str | None
    settings: dict[str, Any]
    settings_key: str
    status: TrialStatus
    ticks_planned: int
    ticks_done: int
    score: int
    soups: int | None
    ended_at: datetime | None
    writer: str | None

    @property
    def info(self) -> TrialInfo:
        return TrialInfo.model_validate(self.settings)


class TickRow(RecordModel):
    trial_id: int
    tick: int
    robot_action: str
    human_action: str
    reward: int
    score: int


class At(RecordModel):
    """Where a record read back belongs."""

    id: int
    trial_id: int
    tick: int


class StoredEvent(EventRow, At):
    pass


class StoredMessage(MessageRow, At):
    pass


class StoredAssignment(AssignmentRow, At):
    pass


class StoredRevision(RevisionRow, At):
    pass


class StoredCall(CallRow, At):
    pass


class StoredModeSwitch(ModeSwitchRow, At):
    pass


class SurveyAnswer(RecordModel):
    id: int
    trial_id: int | None
    participant: str
    question_id: str
    answer: MetricValue
    created_at: datetime
