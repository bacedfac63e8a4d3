"""Reasoning calls beside the game loop, so the loop never waits for a model.

Three ways a call runs, by backend and clock:
- inline backends (rules, replay) answer at once, in the loop;
- with the virtual clock, a slow backend is asked in the loop (wall time does
  not matter there), and its answer takes effect only after as many ticks as
  its measured latency spans: slow models are charged honestly;
- with the wall clock, the call runs on a worker thread and its answer is
  applied, in the loop, on the first tick after it arrives.
In every case `done` runs on the loop's thread, where it re-checks the answer
against the state as it is then (answers can arrive late).
"""

from __future__ import annotations

import concurrent.futures
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass
class _Pending:
    label: str
    done: Callable[[Any], None]
    future: concurrent.futures.Future | None = None
    result: Any = None
    due_tick: int = 0


class CallRunner:
    def __init__(self, inline: bool, virtual_clock: bool, tick_seconds: float) -> None:
        self.inline = inline
        self.virtual = virtual_clock
        self.tick_seconds = tick_seconds
        self._pending: list[_Pending] = []
        self._pool: concurrent.futures.ThreadPoolExecutor | None = None

    def busy(self, label: str) -> bool:
        return any(p.label == label for p in self._pending)

    def submit(self, label: str, work: Callable[[], Any], done: Callable[[Any], None],
               tick: int) -> None:
        """Run `work` (a backend call) and later `done(result)` on the loop's thread."""
        if self.inline:
            done(work())
            return
        if self.virtual:
            start = time.perf_counter()
            result = work()
            lag = math.floor((time.perf_counter() - start) / self.tick_seconds)
            if lag == 0:
                done(result)
            else:
                self._pending.append(_Pending(label, done, result=result, due_tick=tick + lag))
            return
        if self._pool is None:
            # One worker: calls of a session are answered in the order they were asked.
            self._pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="hrtml-call")
        self._pending.append(_Pending(label, done, future=self._pool.submit(work)))

    def poll(self, tick: int) -> None:
        """Apply every answer that has arrived (wall clock) or fallen due (virtual clock)."""
        ready, waiting = [], []
        for p in self._pending:
            arrived = p.future.done() if p.future is not None else p.due_tick <= tick
            (ready if arrived else waiting).append(p)
        self._pending = waiting
        for p in ready:
            p.done(p.future.result() if p.future is not None else p.result)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
