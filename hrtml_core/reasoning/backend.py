"""The protocol every reasoning backend (rules, llama.cpp, litellm, replay) implements."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from hrtml_core.reasoning.requests import Completion, Request


@runtime_checkable
class ReasoningBackend(Protocol):
    """Answers requests. Registered by name through `register_llm_backends`.

    `complete` returns a `Completion` holding either a filled instance of
    `request.response_model` or raw JSON text; the caller validates either one
    (pydantic, then against the game) and retries or falls back on failure.
    Backends may raise: the caller turns any exception into a logged failure.
    """

    name: str

    def complete(self, request: Request) -> Completion: ...
