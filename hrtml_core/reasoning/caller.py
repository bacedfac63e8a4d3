"""The one path every reasoning call takes, whatever the backend.

Ask the backend; validate the answer with pydantic, then against the game;
on failure ask again with the problem shown, within the kind's deadline; past
it, or after the last attempt, the fallback backend (rules) answers and the
fallback is recorded. Every call yields a `CallRecord` for the store.
"""

from __future__ import annotations

import concurrent.futures
import logging
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from pydantic import BaseModel, ValidationError

from hrtml_core.reasoning.backend import ReasoningBackend
from hrtml_core.reasoning.checks import check_answer
from hrtml_core.reasoning.context import build_context
from hrtml_core.reasoning.requests import Completion, Context, Request, RequestKind, Situation

log = logging.getLogger(__name__)

DEFAULT_DEADLINES: dict[RequestKind, float] = {
    RequestKind.GENERATE_GRAPH: 60.0,
    RequestKind.CLASSIFY: 20.0,
    RequestKind.REVISE: 40.0,
    RequestKind.SUGGEST: 40.0,
    RequestKind.ASSIGN: 15.0,
    RequestKind.JUDGE: 15.0,
}
"""Seconds a call may take, retries included, before the fallback answers."""

Renderer = Callable[[RequestKind, Context], list[dict[str, str]]]

WARM_ORDER: tuple[tuple[RequestKind, int | None], ...] = (
    (RequestKind.GENERATE_GRAPH, None),
    (RequestKind.ASSIGN, None),
    (RequestKind.JUDGE, None),
    (RequestKind.CLASSIFY, None),
    (RequestKind.REVISE, 1),
    (RequestKind.REVISE, 2),
    (RequestKind.REVISE, 3),
    (RequestKind.SUGGEST, None),
)
"""One request per template, in the order a trial first needs them (`Reasoner.warm`)."""


@dataclass
class CallRecord:
    """One reasoning call, as logged: who answered, how long it took, what happened."""

    kind: str
    backend: str
    """Who was asked: the backend's name, or the part of a routed backend that answered
    (``rules``, ``local:...``); with ``fallback`` the one whose answer was replaced."""
    latency_ms: float
    tokens_in: int = 0
    tokens_out: int = 0
    outcome: str = "ok"
    """ok | invalid | error | timeout (the backend's last attempt), fallback when it was
    replaced; late | cancelled when the trial ended before the answer was applied
    (`hrtml_core.framework.calls`)."""
    fallback: bool = False
    attempts: int = 1
    error: str = ""
    request_json: str = ""
    response_json: str = ""


@dataclass
class CallResult:
    answer: BaseModel
    record: CallRecord
    errors: list[str] = field(default_factory=list)


class Reasoner:
    """Runs requests through a backend with validation, retries, a deadline and a fallback."""

    def __init__(
        self,
        backend: ReasoningBackend,
        fallback: ReasoningBackend | None = None,
        render: Renderer | None = None,
        deadlines: dict[RequestKind, float] | None = None,
        max_attempts: int = 3,
    ) -> None:
        self.backend = backend
        self.fallback = fallback
        self.render = render
        self.deadlines = {**DEFAULT_DEADLINES, **(deadlines or {})}
        self.max_attempts = max_attempts
        self._pool: concurrent.futures.ThreadPoolExecutor | None = None
        self._local = threading.local()
        self.virtual_seconds = 0.0
        """Simulated latency charged so far (`Completion.virtual_seconds`), for the clock."""

    @property
    def inline(self) -> bool:
        """Whether the backend answers in-process at once (rules): no thread, no timeout."""
        return self.backend.inline

    def executor(self) -> concurrent.futures.ThreadPoolExecutor:
        """The one executor of this reasoner's calls: deadlines and calls beside the loop."""
        if self._pool is None:
            self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=2,
                                                               thread_name_prefix="hrtml-llm")
        return self._pool

    def beside_loop(self, work: Callable[[], Any]) -> Any:
        """Run `work` on an executor thread: its calls ask the backend directly there
        (one hop), their deadline is then checked when the answer comes back."""
        self._local.beside = True
        try:
            return work()
        finally:
            self._local.beside = False

    def call(self, kind: RequestKind, situation: Situation) -> CallResult:
        """Prepare and run a request here and now (waits for the answer)."""
        return self.run(self.prepare(kind, situation))

    def prepare(self, kind: RequestKind, situation: Situation) -> Request:
        """Build the request (context and messages) from the situation as it is now.

        Done on the game loop's thread; `run` may then happen on another one.
        """
        context = build_context(kind, situation)
        messages = self.render(kind, context) if self.render else []
        return Request(kind=kind, context=context, situation=situation, messages=messages)

    def warm(self, situation: Situation) -> int:
        """Before a trial's first call: hand the backend one request per prompt template
        (every kind, revise once per query type), rendered for this trial's kitchen, so
        it can get ready for them (the local backend reads their static parts now rather
        than in the first call of each kind, mid-game). Best effort: a failure is left to
        the first calls. Changes no answer. Returns how many requests were handed over."""
        warm = getattr(self.backend, "warm", None)  # a backend written before warm()
        if warm is None or self.render is None:
            return 0
        requests = [self.prepare(kind, replace(situation, query_type=q))
                    for kind, q in WARM_ORDER]
        try:
            warm(requests)
        except Exception:  # only a warm-up: the first calls pay instead
            log.warning("warming the backend for the trial failed", exc_info=True)
        return len(requests)

    def run(self, request: Request) -> CallResult:
        """Ask, validate, retry within the deadline, else fall back. Never raises for a
        backend's failure (only when no fallback is left)."""
        kind = request.kind
        start = time.perf_counter()
        errors: list[str] = []
        tokens_in = tokens_out = 0
        outcome = "ok"
        attempts = 0
        virtual = 0.0
        asked = self.backend.name
        while attempts < self.max_attempts:
            attempts += 1
            remaining = self.deadlines[kind] - _spent(start, virtual)
            if remaining <= 0:
                outcome = "timeout"
                errors.append("deadline passed")
                break
            try:
                completion = self._complete(request, remaining)
            except concurrent.futures.TimeoutError as exc:  # the deadline, or the backend's own
                outcome = "timeout"
                errors.append(str(exc) or f"no answer within {self.deadlines[kind]:g} s")
                asked = request.asking or asked
                break
            except Exception as exc:  # noqa: BLE001 - a backend bug must not crash the game
                outcome = "error"
                errors.append(f"{type(exc).__name__}: {exc}")
                asked = request.asking or asked
                continue
            tokens_in += completion.tokens_in
            tokens_out += completion.tokens_out
            virtual += completion.virtual_seconds
            self.virtual_seconds += completion.virtual_seconds
            asked = completion.source or self.backend.name
            if _spent(start, virtual) > self.deadlines[kind]:
                outcome = "timeout"
                errors.append(f"no answer within {self.deadlines[kind]:g} s")
                break
            answer, problems = self._validate(request, completion)
            if answer is not None and not problems:
                return CallResult(answer, self._record(request, _spent(start, virtual),
                                                       tokens_in, tokens_out, "ok", False,
                                                       attempts, errors, answer, asked))
            outcome = "invalid"
            errors.extend(problems)
            request.messages = request.messages + _retry_messages(completion, problems)
        return self._fall_back(request, start, virtual, tokens_in, tokens_out, outcome,
                               attempts, errors, asked)

    # ---------------------------------------------------------------------
    def _complete(self, request: Request, remaining: float) -> Completion:
        if self.inline or getattr(self._local, "beside", False):
            return self.backend.complete(request)
        return self.executor().submit(self.backend.complete, request).result(timeout=remaining)

    def _validate(self, request: Request, completion: Completion) -> tuple[BaseModel | None,
                                                                           list[str]]:
        model = request.response_model
        answer = completion.answer
        if answer is not None and not isinstance(answer, model):
            try:
                answer = model.model_validate(answer.model_dump())
            except ValidationError as exc:
                return None, _pydantic_problems(exc)
        if answer is None:
            if not completion.text:
                return None, ["the answer was empty"]
            try:
                answer = model.model_validate_json(_strip_fences(completion.text))
            except ValidationError as exc:
                return None, _pydantic_problems(exc)
        return answer, check_answer(request.kind, answer, request.situation)

    def _fall_back(self, request, start, virtual, tokens_in, tokens_out, outcome, attempts,
                   errors, asked):
        if self.fallback is None or self.fallback is self.backend:
            raise RuntimeError(f"{request.kind.value}: no valid answer and no fallback: "
                               + "; ".join(errors))
        completion = self.fallback.complete(request)
        answer, problems = self._validate(request, completion)
        if answer is None:
            raise RuntimeError(f"the fallback gave no valid {request.kind.value} answer: "
                               + "; ".join(problems))
        record = self._record(request, _spent(start, virtual), tokens_in, tokens_out, outcome,
                              True, attempts, errors + problems, answer, asked)
        return CallResult(answer, record, errors)

    def _record(self, request, seconds, tokens_in, tokens_out, outcome, fallback, attempts,
                errors, answer, asked) -> CallRecord:
        return CallRecord(
            kind=request.kind.value,
            backend=asked,
            latency_ms=seconds * 1000,
            tokens_in=tokens_in,
            tokens_out=tokens_out,
            outcome=outcome,
            fallback=fallback,
            attempts=attempts,
            error="; ".join(errors)[:2000],
            request_json=request.context.model_dump_json(exclude={"kitchen": {"picture"}}),
            response_json=answer.model_dump_json(),
        )

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None


def who_answered(records: Sequence[CallRecord]) -> str:
    """Who answered a message's calls, in words: ``classify: rules; revise: local:X failed
    (invalid), rules fallback answered`` (``hrtml chat``, the browser's panel)."""
    parts = []
    for c in records:
        kind = c.kind.replace("_message", "").replace("_graph", "").replace("_status", "")
        who = (f"{c.backend} failed ({c.outcome}), rules fallback answered"
               if c.fallback else c.backend)
        parts.append(f"{kind}: {who}")
    return "; ".join(parts)


def _spent(start: float, virtual: float) -> float:
    """The call's time so far: a simulated backend's reported latency stands for all of it
    (so a simulation is reproducible), else the time measured."""
    return virtual if virtual > 0 else time.perf_counter() - start


def _pydantic_problems(exc: ValidationError) -> list[str]:
    out = []
    for err in exc.errors()[:5]:
        loc = ".".join(str(p) for p in err["loc"]) or "answer"
        out.append(f"{loc}: {err['msg']}")
    return out


def _strip_fences(text: str) -> str:
    """Models often wrap JSON in ``` fences; take what is between them."""
    s = text.strip()
    if s.startswith("```"):
        s = s.split("\n", 1)[1] if "\n" in s else s[3:]
        if s.rstrip().endswith("```"):
            s = s.rstrip()[:-3]
    return s.strip()


def _retry_messages(completion: Completion, problems: list[str]) -> list[dict[str, str]]:
    said = completion.text if completion.text is not None else (
        completion.answer.model_dump_json() if completion.answer is not None else "")
    return [
        {"role": "assistant", "content": said},
        {"role": "user", "content": "That answer was refused: " + "; ".join(problems)
         + ". Answer again with corrected JSON only."},
    ]


__all__ = ["DEFAULT_DEADLINES", "WARM_ORDER", "CallRecord", "CallResult", "Reasoner", "who_answered"]
