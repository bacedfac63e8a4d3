"""The `rules` backend: every request kind answered without a model.

It fills the same response models an LLM must fill, from the structured
situation, with planners and graph algorithms. It is the default backend
and every other backend's fallback, so it never raises on a valid request.
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.assign import assign
from hrtml_plugins.llm_backends.rules.judge import judge
from hrtml_plugins.llm_backends.rules.suggest import suggest

from hrtml_core.graph.recipes import standard_subtasks
from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.requests import (
    Completion,
    GraphAnswer,
    Request,
    RequestKind,
)


class RulesBackend(Backend):
    """Model-free reasoning: answers at once, in-process."""

    name = "rules"
    inline = True

    def complete(self, request: Request) -> Completion:
        s = request.situation
        kind = request.kind
        if kind == RequestKind.GENERATE_GRAPH:
            answer = GraphAnswer(subtasks=standard_subtasks(s.layout, s.order))
        elif kind == RequestKind.CLASSIFY:
            from hrtml_plugins.llm_backends.rules.understand import classify

            answer = classify(s.message, s)
        elif kind == RequestKind.REVISE:
            from hrtml_plugins.llm_backends.rules.revise import revise_message

            answer = revise_message(s)
        elif kind == RequestKind.SUGGEST:
            answer = suggest(s)
        elif kind == RequestKind.ASSIGN:
            answer = assign(s)
        else:
            answer = judge(s)
        return Completion(answer=answer)
