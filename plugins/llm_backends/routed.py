"""``local+rules``: the rules backend answers what it reads confidently, the model the rest.

The rules backend is exact where the game decides (the first graph, assignments, which
subtasks finished) and reads most messages; a small local model is slow there and
mostly wrong. So each request goes to one of them:

- generate_graph, assign, judge_status: rules (no model call, no cost);
- classify_message: rules when it reads a query type (1, 2 or 3); when it is unsure (0)
  the model scores the four labels;
- revise_graph: rules when its reading yields changes; otherwise the model;
- suggest: the model (the proactive suggestion is where a model has something to add).

Every answer says who gave it (``Completion.source``: ``rules`` or the model's name),
which the call record and the store keep and ``hrtml chat`` prints. A model answer
that fails the checks is retried and then replaced by the rules fallback as always.
"""

from __future__ import annotations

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


class RoutedBackend(Backend):
    """Rules first, the model where rules are unsure. Not inline (the model may answer)."""

    inline = False

    def __init__(self, model: ReasoningBackend, rules: ReasoningBackend | None = None,
                 label: str = "local+rules") -> None:
        self.model = model
        self.rules = rules or RulesBackend()
        self.name = f"{label}({model.name})"
        self.prompts = getattr(model, "prompts", None)
        self.routed: dict[str, int] = {"rules": 0, "model": 0}
        """How many requests each side answered (benchmarks, tests)."""

    def route(self, request: Request) -> Completion | None:
        """The rules' answer when they are sure of it, else None (ask the model)."""
        kind = request.kind
        if kind in MODEL_ONLY:
            return None
        answer = self.rules.complete(request)
        if kind in RULES_ONLY:
            return answer
        got = answer.answer
        if kind == RequestKind.CLASSIFY and isinstance(got, Classification):
            return answer if got.query_type != 0 else None
        if kind == RequestKind.REVISE and isinstance(got, RevisionAnswer):
            return answer if got.revisions else None
        return answer

    def complete(self, request: Request) -> Completion:
        answer = self.route(request)
        if answer is not None:
            self.routed["rules"] += 1
            answer.source = self.rules.name
            return answer
        self.routed["model"] += 1
        completion = self.model.complete(request)
        completion.source = self.model.name
        return completion

    def check_ready(self) -> None:
        self.model.check_ready()

    def close(self) -> None:
        self.model.close()


def routed_local(model_path: str | None = None, **options: Any) -> RoutedBackend:
    """``local+rules[:PATH.gguf]``: the local model (bundled, or the file) behind rules."""
    from hrtml_plugins.llm_backends.local import LocalBackend

    return RoutedBackend(LocalBackend(model_path, **options))


__all__ = ["MODEL_ONLY", "RULES_ONLY", "RoutedBackend", "routed_local"]
