"""Reasoning calls beside the game loop, so the loop never waits for a model.

Three ways a call runs, by backend and clock:
- inline backends (rules, replay) answer at once, in the loop;
- with the virtual clock, a slow backend is asked in the loop (wall time does
  not matter there), and its answer takes effect only after as many ticks as
  its measured latency spans (or the simulated latency it reports,
  `Completion.virtual_seconds`, which then stands for the whole call):
  slow models are charged honestly;
- with the wall clock, the call runs on a worker thread and its answer is
  applied, in the loop, on the first tick after it arrives.
In every case `done` runs on the loop's thread, where it re-checks the answer
against the state as it is then (answers can arrive late).

When the trial ends, `close` accounts for every call that was sent but never
applied: an answer due after the last tick is recorded as ``late`` (its
fallback flag kept, so fallbacks are not under-counted), a call still running
as ``cancelled``. Calls still queued were never sent and are dropped.
"""

from __future__ import annotations

import concurrent.futures
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from hrtml_core.reasoning.caller import CallRecord, Reasoner

LATE = "late"
"""The answer came (or fell due) after the trial's last tick: it was never applied."""
CANCELLED = "cancelled"
"""The call was still running when the trial ended: no answer was waited for."""


@dataclass
class _Pending:
    label: str
    done: Callable[[Any], None]
    work: Callable[[], Any] | None = None
    """Set for calls that run on the executor (wall clock)."""
    future: concurrent.futures.Future | None = None
    result: Any = None
    due_tick: int = 0
    kind: str = ""
    """The request kind, for the record of a call cancelled before it answered."""
    sent_at: float = field(default_factory=time.perf_counter)


class CallRunner:
    """Runs a session's calls beside its loop, on the reasoner's one executor.

    Calls of a session are answered in the order they were asked: on the wall
    clock, one call of the runner is on the executor at a time and the next is
    handed over as soon as it finishes.
    """

    def __init__(self, reasoner: Reasoner, virtual_clock: bool, tick_seconds: float) -> None:
        self.reasoner = reasoner
        self.inline = reasoner.inline
        self.virtual = virtual_clock
        self.tick_seconds = tick_seconds
        self._pending: list[_Pending] = []
        self._queue: list[_Pending] = []
        self._lock = threading.Lock()
        self._running = False
        self.tick = 0
        """The loop's tick as last seen (`submit`, `poll`): when a `done` runs."""

    def busy(self, label: str) -> bool:
        return any(p.label == label for p in self._pending)

    def submit(self, label: str, work: Callable[[], Any], done: Callable[[Any], None],
               tick: int, kind: str = "") -> None:
        """Run `work` (a backend call) and later `done(result)` on the loop's thread.

        `kind` names the request (default: the label) in the record of a call the
        trial's end cancels."""
        self.tick = tick
        if self.inline:
            done(work())
            return
        if self.virtual:
            start, charged = time.perf_counter(), self.reasoner.virtual_seconds
            result = work()
            virtual = self.reasoner.virtual_seconds - charged
            # A simulated latency stands for the whole call: the same trial, every time.
            took = virtual if virtual > 0 else time.perf_counter() - start
            lag = math.floor(took / self.tick_seconds)
            if lag == 0:
                done(result)
            else:
                self._pending.append(_Pending(label, done, result=result, due_tick=tick + lag,
                                              kind=kind or label))
            return
        pending = _Pending(label, done, work=work, kind=kind or label)
        self._pending.append(pending)
        with self._lock:
            self._queue.append(pending)
            self._launch_next()

    def _launch_next(self) -> None:
        """Hand the next queued call to the executor (the lock is held)."""
        if self._running or not self._queue:
            return
        pending = self._queue.pop(0)
        self._running = True
        pending.sent_at = time.perf_counter()
        pending.future = self.reasoner.executor().submit(self.reasoner.beside_loop,
                                                         pending.work)
        pending.future.add_done_callback(self._finished)

    def _finished(self, _future: concurrent.futures.Future) -> None:
        with self._lock:
            self._running = False
            self._launch_next()

    def poll(self, tick: int) -> None:
        """Apply every answer that has arrived (wall clock) or fallen due (virtual clock)."""
        self.tick = tick
        ready, waiting = [], []
        for p in self._pending:
            if p.work is not None:
                arrived = p.future is not None and p.future.done()
            else:
                arrived = p.due_tick <= tick
            (ready if arrived else waiting).append(p)
        self._pending = waiting
        for p in ready:
            p.done(p.future.result() if p.future is not None else p.result)

    def close(self, tick: int | None = None) -> list[CallRecord]:
        """End the runner: drop calls not yet sent, and return a record of each call that
        was sent but never applied (``late`` if it has answered, else ``cancelled``).

        `tick` is the first tick after the trial (for the error text). Called once the
        loop has stopped; a second call returns nothing.
        """
        with self._lock:
            for p in self._queue:
                p.work = None
            self._queue.clear()
            pending, self._pending = self._pending, []
        records = []
        for p in pending:
            if p.future is None and p.work is None and p.result is None:
                continue  # queued, never sent
            record = self._unapplied(p, tick)
            if record is not None:
                records.append(record)
        return records

    def _unapplied(self, p: _Pending, tick: int | None) -> CallRecord | None:
        """The record of a call whose answer the trial will never apply."""
        if p.future is not None and not p.future.done():
            p.future.cancel()  # a call still on its way (wall clock): nothing to wait for
            return CallRecord(kind=p.kind, backend=self.reasoner.backend.name,
                              latency_ms=(time.perf_counter() - p.sent_at) * 1000,
                              outcome=CANCELLED, attempts=0,
                              error="still running when the trial ended")
        result = p.result
        if p.future is not None:
            error = p.future.exception()
            if error is not None:
                return CallRecord(kind=p.kind, backend=self.reasoner.backend.name,
                                  latency_ms=(time.perf_counter() - p.sent_at) * 1000,
                                  outcome="error", error=f"{type(error).__name__}: {error}")
            result = p.future.result()
        record = getattr(result, "record", None)
        if not isinstance(record, CallRecord):
            return None  # the work recorded its own calls as it ran (suggestions)
        when = f"due at tick {p.due_tick}" if p.future is None else "answered"
        end = f", the trial ended at tick {tick}" if tick is not None else ""
        was = ("fallback" if record.fallback else record.outcome)
        note = f"{when} after the trial's last tick{end} (was {was}); never applied"
        return replace(record, outcome=LATE,
                       error=f"{note}; {record.error}" if record.error else note)
