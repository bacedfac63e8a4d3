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

    What a backend offers besides `complete` is declared here, not probed:
    `inline` (answers at once in-process: no thread, no deadline), `check_ready()`
    (raise a clear `HrtmlError` before play when a key, extra or file is missing) and
    `close()`. `BackendBase` gives the defaults.
    """

    name: str
    inline: bool

    def complete(self, request: Request) -> Completion: ...

    def check_ready(self) -> None: ...

    def close(self) -> None: ...


class BackendBase:
    """Defaults for a backend: not inline, always ready, nothing to close."""

    name: str = "backend"
    inline: bool = False

    def check_ready(self) -> None:
        return None

    def close(self) -> None:
        return None
