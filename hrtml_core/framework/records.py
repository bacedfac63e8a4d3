"""What a trial writes, as values: the rows a `TrialSink` receives.

The framework builds these and hands them to its sink (the SQLite store, a
memory sink in tests and evaluation workers); they live here, below the
store, so the Session never imports the store.
"""

from __future__ import annotations

import json
from enum import Enum
from hashlib import sha256
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from hrtml_core.kitchen.seats import Role

Sender = Literal["robot", "human", "system"]
Outcome = Literal["ok", "invalid", "error", "timeout", "fallback", "late", "cancelled",
                  "discarded"]
"""How a call ended. ``fallback``: the rules answered instead. ``late``: the answer came
after the trial's last tick and was never applied (``fallback`` still says whether it was
the rules' answer). ``cancelled``: still running when the trial ended. ``discarded``: an
answer asked ahead (`framework.ahead`) that was not takeable when the chef was free, or
never needed."""
UNAPPLIED: tuple[Outcome, ...] = ("late", "cancelled", "discarded")


def json_default(value: Any) -> Any:
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, set | frozenset):
        return sorted(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def dumps(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), ensure_ascii=False, default=json_default)


class RecordModel(BaseModel):
    """Typos in field names are errors; fields stored as JSON accept their column name too.

    A field listed in `_json` (say `graph`) holds a Python value and is
    stored in the column `graph_json`; `graph_json=` with JSON text is
    accepted as well (empty text meaning None), which is also how rows read
    back are decoded and lets a logged record with `*_json` strings in.
    """

    model_config = ConfigDict(extra="forbid")
    _json: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="before")
    @classmethod
    def _decode_json_columns(cls, data: Any) -> Any:
        if cls._json and isinstance(data, dict):
            for name in cls._json:
                column = name + "_json"
                if column in data:
                    data = dict(data)
                    text = data.pop(column)
                    if isinstance(text, str | bytes):  # empty text: no value (None)
                        text = json.loads(text) if text.strip() else None
                    data[name] = text
        return data


def settings_key(*, layout: str, mode: str, human: str, participant: str | None, seed: int,
                 seconds: float, backend: str, planner: str) -> str:
    """A stable hash of the settings that define a trial in an evaluation (hex, 32 chars)."""
    defining = {"layout": layout, "mode": mode, "human": human, "participant": participant,
                "seed": int(seed), "seconds": float(seconds), "backend": backend,
                "planner": planner}
    text = json.dumps(defining, sort_keys=True, separators=(",", ":"))
    return sha256(text.encode()).hexdigest()[:32]


class TrialInfo(RecordModel):
    """What a trial is: the settings that define it, plus any others worth keeping."""

    layout: str
    mode: str
    backend: str
    planner: str
    human: str
    seed: int
    seconds: float
    ticks_planned: int = Field(ge=0)
    participant: str | None = None
    extra: dict[str, Any] = Field(default_factory=dict)
    """Settings kept with the trial but not part of its identity (tick length, prompt set)."""

    @property
    def settings_key(self) -> str:
        return settings_key(layout=self.layout, mode=self.mode, human=self.human,
                            participant=self.participant, seed=self.seed,
                            seconds=self.seconds, backend=self.backend, planner=self.planner)


class EventRow(RecordModel):
    """A kitchen event; `chef` is the chef's index (None for the kitchen's own events)."""

    _json = ("ingredients",)
    kind: str
    chef: int | None = None
    position: int | None = None
    item: str | None = None
    ingredients: list[str] = Field(default_factory=list)
    points: int = 0

    @classmethod
    def from_event(cls, event: Any) -> EventRow:
        """From the kitchen's `Event` NamedTuple (its tick is the TickRecord's)."""
        kind = event.kind
        return cls(kind=kind.value if isinstance(kind, Enum) else str(kind), chef=event.chef,
                   position=event.position, item=event.item,
                   ingredients=list(event.ingredients), points=event.points)


class MessageRow(RecordModel):
    """A line of dialogue; `kind` e.g. chat, reply, question, instruction, suggestion, answer."""

    sender: Sender
    kind: str
    text: str


class AssignmentRow(RecordModel):
    """The Manager gave a chef a subtask (subtask None: nothing to do)."""

    chef: Role
    subtask_id: int | None = None
    subtask_name: str | None = None
    instruction: str | None = None


class RevisionRow(RecordModel):
    """The subtask graph after a revision, why it was revised and what changed."""

    _json = ("graph", "changes")
    reason: str
    query_type: str | None = None
    graph: Any
    changes: Any = Field(default_factory=list)


class CallRow(RecordModel):
    """One backend call: its cost, how it ended, and what was asked and answered."""

    _json = ("request", "response")
    kind: str
    backend: str
    latency_ms: float
    tokens_in: int | None = None
    tokens_out: int | None = None
    outcome: Outcome
    fallback: bool = False
    attempts: int = 1
    error: str | None = None
    request: Any = None
    response: Any = None


class ModeSwitchRow(RecordModel):
    """The feedback mode changed (adaptive mode), with the evidence for it."""

    _json = ("reason",)
    from_mode: str
    to_mode: str
    reason: Any = None


class TickRecord(RecordModel):
    """Everything one tick writes; `Store.record_tick` stores it in one transaction."""

    tick: int = Field(ge=0)
    robot_action: str
    human_action: str
    reward: int = 0
    score: int = 0
    events: list[EventRow] = Field(default_factory=list)
    messages: list[MessageRow] = Field(default_factory=list)
    assignments: list[AssignmentRow] = Field(default_factory=list)
    revisions: list[RevisionRow] = Field(default_factory=list)
    calls: list[CallRow] = Field(default_factory=list)
    mode_switches: list[ModeSwitchRow] = Field(default_factory=list)
