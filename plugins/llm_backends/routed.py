"""``local+rules``: the rules backend answers what it reads confidently, the model the rest.

The rules backend is exact where the game decides (the first graph, assignments, which
subtasks finished) and reads most messages; a small local model is slow there and
mostly wrong. So each request goes to one of them:

- generate_graph, assign, judge_status: rules (no model call, no cost);
- classify_message: rules when it reads a query type (1, 2 or 3); when it is unsure (0)
  the model scores the four labels, and its pick stands when it holds at least
  ``MIN_CONFIDENCE`` of their probability (else the rules' clarifying question does);
- revise_graph: rules when its reading yields changes; otherwise the model;
- suggest: the model (the proactive suggestion is where a model has something to add).

Every answer says who gave it (``Completion.source``: ``rules`` or the model's name),
which the call record and the store keep and ``hrtml chat`` prints. A model answer
that fails the checks is retried and then replaced by the rules fallback as always.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.reasoning.backend import Backend, ReasoningBackend
from hrtml_core.reasoning.requests import (
    Classification,
    Completion,
    Request,
    RequestKind,
    RevisionAnswer,
)

RULES_ONLY = frozenset({RequestKind.GENERATE_GRAPH, RequestKind.ASSIGN, RequestKind.JUDGE})
MODEL_ONLY = frozenset({RequestKind.SUGGEST})
MIN_CONFIDENCE = 0.5
"""A model's query type counts only with at least this share of the four labels'
probability; below it the rules' "unsure" stands (and its clarifying question)."""


class RoutedBackend(Backend):
    """Rules first, the model where rules are unsure. Not inline (the model may answer)."""

    inline = False

    def __init__(self, model: ReasoningBackend, rules: ReasoningBackend | None = None,
                 label: str = "local+rules", min_confidence: float = MIN_CONFIDENCE) -> None:
        self.model = model
        self.min_confidence = min_confidence
        self.rules = rules or RulesBackend()
        self.name = f"{label}({model.name})"
        self.prompts = getattr(model, "prompts", None)
        self.routed: dict[str, int] = {"rules": 0, "model": 0}
        """How many requests each side answered (benchmarks, tests)."""

    def route(self, request: Request) -> tuple[Completion | None, bool]:
        """The rules' answer (None for suggest) and whether they are sure of it."""
        kind = request.kind
        if kind in MODEL_ONLY:
            return None, False
        answer = self.rules.complete(request)
        got = answer.answer
        if kind == RequestKind.CLASSIFY and isinstance(got, Classification):
            return answer, got.query_type != 0
        if kind == RequestKind.REVISE and isinstance(got, RevisionAnswer):
            return answer, bool(got.revisions)
        return answer, True

    def complete(self, request: Request) -> Completion:
        request.asking = self.rules.name
        rules, sure = self.route(request)
        if rules is not None and sure:
            return self._answered(rules, self.rules.name, "rules")
        request.asking = self.model.name  # a timeout from here on is the model's
        completion = self.model.complete(request)
        unsure = completion.confidence is not None and completion.confidence < self.min_confidence
        if rules is not None and request.kind == RequestKind.CLASSIFY and unsure:
            return self._answered(rules, self.rules.name, "rules")  # both unsure: ask
        return self._answered(completion, self.model.name, "model")

    def _answered(self, completion: Completion, source: str, side: str) -> Completion:
        self.routed[side] += 1
        completion.source = source
        return completion

    def check_ready(self) -> None:
        self.model.check_ready()

    def warm(self, requests: Sequence[Request]) -> None:
        """Warm the model for the kinds it may be asked (never generate, assign, judge)."""
        self.model.warm([r for r in requests if r.kind not in RULES_ONLY])

    def close(self) -> None:
        self.model.close()


def routed_local(model_path: str | None = None, **options: Any) -> RoutedBackend:
    """``local+rules[:PATH.gguf]``: the local model (bundled, or the file) behind rules."""
    from hrtml_plugins.llm_backends.local import LocalBackend

    return RoutedBackend(LocalBackend(model_path, **options))


__all__ = ["MODEL_ONLY", "RULES_ONLY", "RoutedBackend", "routed_local"]
