"""The `replay` backend: answers from the calls a trial recorded in a store.

A trial run with any backend stores every reasoning call's answer
(`backend_calls.response_json`). Replaying it gives, per request kind, those
answers again in the order they were recorded, so the trial can be re-run or
re-analysed (another feedback mode's wording, a changed report) without the
model, and tests that involve a model's answers are deterministic.

    backend = ReplayBackend("runs/study.db", trial_id=12)   # or the latest trial
    Session(SessionConfig(layout="easy"), human, backend=backend, pm=pm).run()

When a kind has no recorded answer left (the re-run went somewhere the
original did not), `complete` raises `ReplayExhausted`; the Reasoner logs that
call as an error and the rules backend answers it. Answers are validated
again like any backend's: an answer the game now refuses is replaced the same
way.

What is replayed is what was *used*: for a recorded call that fell back, the
fallback's answer; a call whose answer was never applied (late, cancelled, a
prefetched answer discarded) is skipped, and a prefetched assign answer that was
applied (`assign_ahead`, see `framework.ahead`) is replayed as the assign answer
it was, in the order it was applied. The replay answers at once (`inline`), so a trial recorded
with a slow backend on the virtual clock is reproduced without the latency
lag; `last_call` gives the recorded call (latency, tokens) for whoever wants
to charge it.
"""

from __future__ import annotations

import json
from collections import Counter, deque
from pathlib import Path
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.framework.ahead import LABEL as ASKED_AHEAD
from hrtml_core.framework.records import UNAPPLIED
from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.requests import Completion, Request, RequestKind
from hrtml_core.store import Store, StoredCall


class ReplayError(HrtmlError):
    """The store or trial to replay cannot be used (no file, no such trial, no calls)."""


class ReplayExhausted(LookupError):
    """No recorded answer left for a request kind (the Reasoner falls back)."""


class ReplayBackend(Backend):
    """Recorded answers of one trial, in order, per request kind."""

    name = "replay"
    inline = True

    def __init__(self, db: str | Path, trial_id: int | None = None) -> None:
        self.db = Path(db)
        if not self.db.is_file():
            raise ReplayError(f"cannot replay {self.db}: no such store file")
        with Store(self.db) as store:
            trials = store.trials()
            if not trials:
                raise ReplayError(f"cannot replay {self.db}: the store has no trials")
            if trial_id is None:
                trial_id = trials[-1].id  # the only, or the latest, trial
            elif trial_id not in {t.id for t in trials}:
                raise ReplayError(f"cannot replay trial {trial_id}: {self.db} has trials "
                                  + ", ".join(str(t.id) for t in trials))
            self.trial = store.trial(trial_id)
            self.recorded: list[StoredCall] = store.backend_calls(trial_id)
        self.trial_id = trial_id
        self._queues: dict[str, deque[StoredCall]] = {}
        for call in self.recorded:
            if call.outcome in UNAPPLIED:
                continue  # never applied: the trial did not use it
            kind = RequestKind.ASSIGN.value if call.kind == ASKED_AHEAD else call.kind
            self._queues.setdefault(kind, deque()).append(call)
        self._used = Counter({kind: len(q) for kind, q in self._queues.items()})
        self.last_call: StoredCall | None = None
        """The recorded call behind the last answer given."""
        self.missed: Counter[str] = Counter()
        """Requests per kind that found no recorded answer left."""

    def __repr__(self) -> str:
        return f"ReplayBackend({str(self.db)!r}, trial_id={self.trial_id})"

    def check_ready(self) -> None:
        """Ready once built (the constructor read the store); raises if nothing was recorded."""
        if not self.recorded:
            raise ReplayError(f"cannot replay trial {self.trial_id} of {self.db}: it recorded "
                              "no backend calls")

    @property
    def remaining(self) -> dict[str, int]:
        """Recorded answers not yet given, per request kind."""
        return {kind: len(q) for kind, q in self._queues.items() if q}

    def complete(self, request: Request) -> Completion:
        kind = request.kind.value
        queue = self._queues.get(kind)
        if not queue:
            self.missed[kind] += 1
            raise ReplayExhausted(f"replay of trial {self.trial_id} ({self.db.name}): no "
                                  f"recorded {kind} answer left ({self._used[kind]} used in the trial)")
        call = queue.popleft()
        self.last_call = call
        answer = request.response_model.model_validate(_decode(call.response))
        return Completion(answer=answer)


def _decode(value: Any) -> Any:
    """The stored response as a Python value (it may have been stored as JSON text in JSON)."""
    for _ in range(2):
        if not isinstance(value, str | bytes):
            break
        value = json.loads(value)
    return value


__all__ = ["ReplayBackend", "ReplayError", "ReplayExhausted"]
