"""What a reasoning backend is, and what its registration claims of ``--llm`` values.

Two sides:

- the object a factory builds follows :class:`ReasoningBackend` (``name``, ``inline``,
  ``complete``, ``check_ready``, ``warm``, ``close``); :class:`Backend` gives every part but
  ``complete`` a default, so a backend writes only what it has;
- the registration (``register(name, factory, **claims)`` in ``register_llm_backends``)
  says which ``--llm`` values build it and whether ``auto`` may pick it: the keywords are
  the fields of :class:`BackendClaims`, read by :mod:`hrtml_core.reasoning.select`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

from hrtml_core.reasoning.requests import Completion, Request

if TYPE_CHECKING:
    from hrtml_core.reasoning.select import Choice


@runtime_checkable
class ReasoningBackend(Protocol):
    """Answers requests. Registered by name through `register_llm_backends`.

    `complete` returns a `Completion` holding either a filled instance of
    `request.response_model` or raw JSON text; the caller validates either one
    (pydantic, then against the game) and retries or falls back on failure.
    Backends may raise: the caller turns any exception into a logged failure.

    What a backend offers besides `complete` is declared here, not probed:
    `inline` (answers at once in-process: no thread, no deadline), `check_ready()`
    (raise a clear `HrtmlError` before play when a key, extra or file is missing),
    `warm(requests)` (get ready for a trial's prompts) and `close()`. `Backend` gives
    the defaults.
    """

    name: str
    """What the store records as the backend of each call (``local:SmolLM2...``)."""
    inline: bool
    """True: answers at once, in-process (no thread, no deadline); rules and replay are."""

    def complete(self, request: Request) -> Completion: ...

    def check_ready(self) -> None:
        """Raise an ``HrtmlError`` (naming what to install or set) if calls cannot work."""
        ...

    def close(self) -> None:
        """Release what the backend holds (connections, threads); called when done."""
        ...

    def warm(self, requests: Sequence[Request]) -> None:
        """Prepare for a trial, before its first call: `requests` is one request per
        prompt template, rendered for the trial's kitchen (the local backend reads each
        template's static part now, so no first call pays it mid-game). Must not change
        any answer."""
        ...


class Backend:
    """A base for backends: every part of :class:`ReasoningBackend` but ``complete``.

    Not inline, ready once built, nothing to release. ``choice`` is set by
    ``select.resolve_backend`` to the ``--llm`` choice it was built from.
    """

    name: str = "backend"
    inline: bool = False
    choice: Choice | None = None
    prompts: str | None = None
    """The prompt set to use when none is named (None: the registered default)."""

    def complete(self, request: Request) -> Completion:
        raise NotImplementedError(f"{type(self).__name__} does not implement complete()")

    def check_ready(self) -> None:
        return None

    def close(self) -> None:
        return None

    def warm(self, requests: Sequence[Request]) -> None:
        return None


ArgRule = Literal["none", "optional", "required"]


@dataclass(frozen=True)
class BackendClaims:
    """Which ``--llm`` values a registered backend owns: the keywords of its ``register``.

    ``register("local", factory, prefixes=("local",), describe=...)`` owns ``local`` and
    ``local:ARG``; the factory is then called as ``factory(ARG)``, or ``factory()``
    without one. A backend that claims nothing is still reachable as ``NAME[:ARG]``.
    """

    prefixes: tuple[str, ...] = ()
    """Words that select the backend, alone (``local``) or with an argument
    (``local:/path/model.gguf``)."""
    arg: ArgRule = "optional"
    """Whether a prefix takes an argument: ``none`` (``rules``), ``optional`` (``local``
    or ``local:PATH``), ``required`` (``replay:DB``)."""
    missing: str = ""
    """The error when a required argument is missing, or a colon has nothing after it."""
    aliases: Mapping[str, str | None] = field(default_factory=dict)
    """Whole values that stand for this backend with an argument (None: none), like
    ``{"gpt4o": "openai/gpt-4o"}``."""
    matches: Callable[[str], bool] | None = None
    """Claims whole values no prefix or alias took (litellm: anything with a ``/``); the
    value is the argument."""
    describe: str | Callable[[str | None], str] = "registered backend"
    """Why this backend, as ``hrtml llm which`` says it; a callable gets the argument."""
    forms: tuple[str, ...] = ()
    """How the owned values read in the error listing the accepted forms
    (``"local:PATH.gguf"``)."""
    available: Callable[[], bool] | None = None
    """Whether it can run here, checked without building it or importing heavy libraries
    (``--llm auto`` asks the ``local`` backend)."""

    def __post_init__(self) -> None:
        words = [*self.prefixes, *self.aliases, *self.forms]
        if isinstance(self.prefixes, str) or isinstance(self.forms, str) \
                or not all(isinstance(w, str) and w for w in words):
            raise TypeError("prefixes, aliases and forms must hold non-empty strings")
        if self.arg not in ("none", "optional", "required"):
            raise TypeError(f"arg must be 'none', 'optional' or 'required', not {self.arg!r}")
        if not all(v is None or isinstance(v, str) for v in self.aliases.values()):
            raise TypeError("an alias stands for an argument (a string) or for None")
        for name, value in (("matches", self.matches), ("available", self.available)):
            if value is not None and not callable(value):
                raise TypeError(f"{name} must be callable, not {value!r}")
        if not (isinstance(self.describe, str) or callable(self.describe)):
            raise TypeError(f"describe must be a string or callable, not {self.describe!r}")

    def reason(self, arg: str | None) -> str:
        return self.describe(arg) if callable(self.describe) else self.describe


CLAIM_NAMES: tuple[str, ...] = tuple(f.name for f in fields(BackendClaims))
"""The keywords ``register`` takes for an ``llm_backend``."""


__all__ = ["CLAIM_NAMES", "Backend", "BackendClaims", "ReasoningBackend"]
