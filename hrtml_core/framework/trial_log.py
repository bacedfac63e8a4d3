"""What one tick collects for the sink, and how it becomes a `TickRecord`.

The Session notes messages, assignments, revisions, calls and mode switches
as they happen during a tick; at the end of the tick the log is turned into
one `TickRecord` and handed to the `TrialSink` in one piece.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hrtml_core.framework.feedback import ModeSwitch
from hrtml_core.framework.records import (
    UNAPPLIED,
    AssignmentRow,
    CallRow,
    EventRow,
    MessageRow,
    ModeSwitchRow,
    RevisionRow,
    TickRecord,
)
from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.subtask import Subtask
from hrtml_core.kitchen.state import Event
from hrtml_core.reasoning.caller import CallRecord


@dataclass
class TickLog:
    """Everything said, decided and asked during one tick."""

    messages: list[tuple[str, str, str]] = field(default_factory=list)
    """(sender, kind, text)"""
    assignments: list[tuple[str, Subtask | None, str]] = field(default_factory=list)
    revisions: list[tuple[str, int | None, list[str]]] = field(default_factory=list)
    calls: list[CallRecord] = field(default_factory=list)
    switches: list[ModeSwitch] = field(default_factory=list)

    def record(self, *, tick: int, actions: dict[str, str], reward: int, score: int,
               events: list[Event], graph: SubtaskGraph | None) -> TickRecord:
        """The tick as one record; the graph is stored only on ticks that revised it."""
        graph_json: Any = graph.to_json() if graph is not None and self.revisions else None
        return TickRecord(
            tick=tick, robot_action=actions["robot"], human_action=actions["human"],
            reward=reward, score=score,
            events=[EventRow.from_event(e) for e in events],
            messages=[MessageRow(sender=s, kind=k, text=t) for s, k, t in self.messages],
            assignments=[AssignmentRow(chef=c, subtask_id=s.id if s else None,
                                       subtask_name=s.name if s else None,
                                       instruction=i or None)
                         for c, s, i in self.assignments],
            revisions=[RevisionRow(reason=r, query_type=None if q is None else str(q),
                                   graph=graph_json, changes=ch)
                       for r, q, ch in self.revisions],
            calls=[call_row(c) for c in self.calls],
            mode_switches=[ModeSwitchRow(from_mode=s.from_mode, to_mode=s.to_mode,
                                         reason=s.reason) for s in self.switches],
        )


def call_row(c: CallRecord) -> CallRow:
    """A call as stored: ``fallback`` as its outcome when the rules answered, unless the
    answer was never applied (late, cancelled), which says more."""
    outcome = c.outcome if c.outcome in UNAPPLIED or not c.fallback else "fallback"
    return CallRow(kind=c.kind, backend=c.backend, latency_ms=c.latency_ms,
                   tokens_in=c.tokens_in, tokens_out=c.tokens_out, outcome=outcome,
                   fallback=c.fallback, attempts=c.attempts, error=c.error or None,
                   request_json=c.request_json, response_json=c.response_json)
