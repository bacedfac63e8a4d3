"""The `degraded` backend: any backend made slow and fallible, as an LLM of HRT-ML's time was.

    --llm degraded:rules?latency=2.5&misread=0.2&bad_advice=0.2&wrong_assign=0.2

wraps the inner backend (`rules` when nothing is named) and, per call:

- **latency**: each attempt takes a lognormal time, median `latency` seconds, shape
  `spread`; it is reported as `Completion.virtual_seconds`, so the virtual clock
  (`hrtml eval`) charges it without waiting, and the Reasoner's deadline counts it
  (`sleep=1` really waits, for play on the wall clock);
- **misread** (classify, revise): the human's message is taken for another query type,
  or the plan change it asked for is acknowledged and not made;
- **bad_advice** (suggest): the suggestion is useless ("let's keep going") or wrong
  (the division of labour the rules would propose, the other way round);
- **wrong_assign** (assign): the human or the robot gets some other open subtask, with
  the instruction for that one.

An error rate is the rate at `T = capability` (the task complexity of
`hrtml_core.framework.capability`); it scales with `T / capability`, at most
doubled, so the same model errs more on a harder kitchen (HRT-ML's finding that
advice degrades when the task exceeds the LLM). A wrong answer the game checks
refuse is retried by the Reasoner like any model's, and falls back after three.

**Common random numbers**: every request kind draws its latencies and its errors from
streams of its own (seeded from `seed` and the kind), so the n-th assignment of a
trial is as late and as wrong in every feedback mode, however many suggestions or
classifications a mode asked for before it: a paired comparison of two modes is
then the modes' difference, not the luck of the draw.

**Defaults are assumptions, not measurements**: they stand for the hosted LLM of
HRT-ML's study (GPT-4 era chat latency of a few seconds per call, one answer in five
off on a kitchen of medium complexity), and `--llm degraded:rules` with no parameters
is the condition the simulated population is fitted under (docs/humans.md).
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Sequence
from typing import Any
from urllib.parse import parse_qsl

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from hrtml_core.errors import HrtmlError
from hrtml_core.graph.progress import feasible
from hrtml_core.graph.revisions import SetNotes
from hrtml_core.graph.subtask import Status, TaskType
from hrtml_core.kitchen.layout import Layout
from hrtml_core.reasoning.backend import Backend, ReasoningBackend
from hrtml_core.reasoning.instructions import instruction
from hrtml_core.reasoning.requests import (
    AssignmentAnswer,
    Classification,
    Completion,
    Request,
    RequestKind,
    RevisionAnswer,
    SuggestionAnswer,
)

USELESS_ADVICE = "We're doing fine; let's just keep going as we are."
MISREAD_REPLY = "Okay, got it."
MISREAD_QUESTION = "Sorry, what do you mean?"


class DegradedParams(BaseModel):
    """The knobs after ``?``; each documented default is an assumption (see the module)."""

    model_config = ConfigDict(extra="forbid")

    latency: float = Field(default=2.5, ge=0, le=60)
    """Median seconds per attempt."""
    spread: float = Field(default=0.5, ge=0, le=2)
    """Lognormal shape of the latency (0: always the median)."""
    misread: float = Field(default=0.2, ge=0, le=1)
    bad_advice: float = Field(default=0.2, ge=0, le=1)
    wrong_assign: float = Field(default=0.2, ge=0, le=1)
    capability: float = Field(default=0.5, gt=0, le=1)
    """The task complexity at which the rates hold as given."""
    seed: int = 0
    sleep: bool = False
    """Really wait the latency (wall-clock play); otherwise it is only charged."""


def parse_spec(arg: str | None) -> tuple[str, DegradedParams]:
    """``INNER?k=v&k=v`` (or ``?k=v``, or nothing) -> the inner backend's value and params."""
    inner, _, query = (arg or "").partition("?")
    pairs = parse_qsl(query, keep_blank_values=True, strict_parsing=False)
    seen = [k for k, _ in pairs]
    if len(seen) != len(set(seen)):
        raise HrtmlError(f"degraded: a parameter is given twice in {query!r}")
    try:
        params = DegradedParams.model_validate(dict(pairs))
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"]) or "parameters"
        known = ", ".join(DegradedParams.model_fields)
        raise HrtmlError(f"degraded: {where}: {err['msg']} (parameters: {known})") from None
    inner = inner.strip() or "rules"
    if inner.split(":", 1)[0] == "degraded":
        raise HrtmlError("degraded: the inner backend cannot itself be degraded")
    return inner, params


class DegradedBackend(Backend):
    """An inner backend's answers, late and sometimes wrong, reproducibly from `seed`."""

    inline = False

    def __init__(self, arg: str | None = None, inner: ReasoningBackend | None = None) -> None:
        value, self.params = parse_spec(arg)
        self.inner = inner or _build_inner(value)
        self.name = f"degraded:{self.inner.name}"
        self._streams: dict[str, random.Random] = {}
        self._complexity: dict[int, float] = {}
        self.injected: dict[str, int] = {}
        """Errors put in, per kind (misread, bad_advice, wrong_assign)."""

    def __repr__(self) -> str:
        return f"DegradedBackend({self.inner.name!r}, {self.params.model_dump()})"

    def check_ready(self) -> None:
        self.inner.check_ready()

    def warm(self, requests: Sequence[Request]) -> None:
        self.inner.warm(requests)

    def close(self) -> None:
        self.inner.close()

    def rate(self, rate: float, layout: Layout) -> float:
        """The error rate on this layout: `rate` scaled by T / capability, at most doubled."""
        from hrtml_core.framework.capability import task_complexity

        t = self._complexity.get(id(layout))
        if t is None:
            t = self._complexity[id(layout)] = task_complexity(layout)
        return min(1.0, rate * min(2.0, t / self.params.capability))

    def stream(self, kind: RequestKind, purpose: str) -> random.Random:
        """The random stream of one request kind and purpose ("latency", "errors")."""
        key = f"{kind.value}/{purpose}"
        rng = self._streams.get(key)
        if rng is None:
            rng = self._streams[key] = random.Random(f"degraded-{self.params.seed}-{key}")
        return rng

    def _latency(self, kind: RequestKind) -> float:
        p = self.params
        if p.latency <= 0:
            return 0.0
        if not p.spread:
            return p.latency
        return p.latency * math.exp(self.stream(kind, "latency").gauss(0.0, p.spread))

    def complete(self, request: Request) -> Completion:
        seconds = self._latency(request.kind)
        if self.params.sleep and seconds:
            time.sleep(seconds)
        done = self.inner.complete(request)
        answer = done.answer
        if answer is not None:
            answer = self._degrade(request, answer)
        return Completion(answer=answer, text=done.text, tokens_in=done.tokens_in,
                          tokens_out=done.tokens_out,
                          virtual_seconds=done.virtual_seconds
                          + (0.0 if self.params.sleep else seconds))

    # ------------------------------------------------------------ errors --
    def _hit(self, what: str, rate: float, request: Request) -> bool:
        if self.stream(request.kind, "errors").random() >= self.rate(
                rate, request.situation.layout):
            return False
        self.injected[what] = self.injected.get(what, 0) + 1
        return True

    def _degrade(self, request: Request, answer: BaseModel) -> BaseModel:
        p, kind = self.params, request.kind
        rng = self.stream(kind, "errors")
        if kind == RequestKind.CLASSIFY and isinstance(answer, Classification) \
                and self._hit("misread", p.misread, request):
            other = rng.choice([q for q in (0, 1, 2, 3) if q != answer.query_type])
            return Classification(query_type=other,
                                  question=MISREAD_QUESTION if other == 0 else "")
        if kind == RequestKind.REVISE and isinstance(answer, RevisionAnswer) \
                and answer.revisions and self._hit("misread", p.misread, request):
            return RevisionAnswer(reply=MISREAD_REPLY, revisions=[])
        if kind == RequestKind.SUGGEST and isinstance(answer, SuggestionAnswer) \
                and self._hit("bad_advice", p.bad_advice, request):
            return self._bad_suggestion(request)
        if kind == RequestKind.ASSIGN and isinstance(answer, AssignmentAnswer) \
                and self._hit("wrong_assign", p.wrong_assign, request):
            return self._wrong_assignment(request, answer)
        return answer

    def _bad_suggestion(self, request: Request) -> SuggestionAnswer:
        """Useless half the time; otherwise the rules' division of labour reversed."""
        s = request.situation
        graph = s.graph
        rng = self.stream(request.kind, "errors")
        if graph is None or rng.random() < 0.5:
            return SuggestionAnswer(coordinator_suggestion=USELESS_ADVICE, revisions=[])
        rest = [n for n in graph.subtasks if n.status != Status.SUCCESS and not n.temporary
                and n.preferred is None]
        fetch = [n.id for n in rest if n.item in ("onion", "tomato")]
        serve = [n.id for n in rest if n.item in ("dish", "soup")]
        human, words, robot_words = (serve, "dishes and serving", "the ingredients") \
            if rng.random() < 0.5 else (fetch, "the ingredients", "dishes and serving")
        if not human:
            return SuggestionAnswer(coordinator_suggestion=USELESS_ADVICE, revisions=[])
        text = f"How about you handle {words} and I take care of {robot_words}?"
        return SuggestionAnswer(coordinator_suggestion="", preference_suggestion=text,
                                revisions=[SetNotes(ids=human, notes=f"human handles {words}",
                                                    preferred="human")])

    def _wrong_assignment(self, request: Request, answer: AssignmentAnswer) -> AssignmentAnswer:
        """Some other open subtask for one of the chefs (the game checks may refuse it)."""
        s = request.situation
        if s.graph is None:
            return answer
        rng = self.stream(request.kind, "errors")
        who = "human" if answer.human_subtask is not None and (
            answer.robot_subtask is None or rng.random() < 0.5) else "robot"
        right = answer.human_subtask if who == "human" else answer.robot_subtask
        held = s.state.chefs[s.chef_index(who)].held
        options = [n for n in s.graph.ready() if n.id not in (answer.human_subtask,
                                                             answer.robot_subtask)
                   and n.task_type != TaskType.MOVING and n.assignee is None
                   and feasible(n, held, s.layout)]
        wrong = rng.choice(options) if options else None
        if who == "robot":
            return answer.model_copy(update={"robot_subtask": wrong.id if wrong else None})
        if wrong is None:
            return answer.model_copy(update={"human_subtask": None, "instruction": ""})
        cell = s.state.chefs[s.human].cell
        text = instruction(wrong, s.layout, cell, s.costs) if right is not None else ""
        return answer.model_copy(update={"human_subtask": wrong.id, "instruction": text})


def _build_inner(value: str) -> ReasoningBackend:
    if value == "rules":
        from hrtml_plugins.llm_backends.rules.backend import RulesBackend

        return RulesBackend()
    from hrtml_core.plugins import get_plugin_manager
    from hrtml_core.reasoning.select import resolve_backend

    return resolve_backend(value, get_plugin_manager())


def degraded(arg: str | None = None, **kwargs: Any) -> DegradedBackend:
    return DegradedBackend(arg, **kwargs)


__all__ = ["DegradedBackend", "DegradedParams", "parse_spec"]
