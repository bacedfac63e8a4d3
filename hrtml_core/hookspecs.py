"""The plugin hooks of hrtml: every swappable part is registered by name through one of these.

The ``register_<kind>(register)`` hooks hand plugins a ``register(name, factory)`` callable
instead of asking them to return things: the host owns the registry, so it can refuse a
duplicate name (naming both plugins) and record where each name came from.
The reference, with the protocols the registered objects follow, is ``docs/hooks.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:  # typer is only needed for the annotation; plugins import it themselves
    import typer

hookspec = pluggy.HookspecMarker("hrtml")
hookimpl = pluggy.HookimplMarker("hrtml")

Register = Callable[..., None]
"""``register(name, factory, **options)``: ``factory`` is a class or callable that builds the
thing. Only ``register_llm_backends`` takes options: the ``--llm`` values the backend owns
(``hrtml_core.reasoning.backend.BackendClaims``)."""


@hookspec
def register_feedback_modes(register: Register) -> None:
    """Register feedback modes: when the robot speaks and what the human may say.

    A mode is chosen per session by name (``inactive``, ``active``, ...), so studies can
    compare modes without code changes.
    """


@hookspec
def register_planners(register: Register) -> None:
    """Register planners: paths and costs for a chef to reach a tile.

    The factory builds an object following ``hrtml_core.planning.protocol`` (``plan`` and
    ``cost``); edge costs and robot motion depend only on that protocol, never on a planner.
    """


@hookspec
def register_llm_backends(register: Register) -> None:
    """Register LLM backends: structured completions for Coordinator and Manager calls.

    Backends are plugins so heavy or optional libraries (llama_cpp, litellm) are imported only
    by the backend that needs them, and a missing extra fails only when that backend is used.
    ``register(name, factory, prefixes=..., aliases=..., matches=..., ...)`` also says which
    ``--llm`` values build the backend (the fields of ``BackendClaims``).
    """


@hookspec
def register_prompt_sets(register: Register) -> None:
    """Register prompt sets: the prompt templates, as files.

    Prompts are data, not code: a plugin can ship a whole set and a session picks it by name.
    """


@hookspec
def register_human_models(register: Register) -> None:
    """Register simulated human partners used by headless evaluation.

    Evaluation runs the same session loop as play, with a human model instead of a browser.
    """


@hookspec
def register_envs(register: Register) -> None:
    """Register environments for learning agents (PettingZoo, Gymnasium) over the kitchen.

    The factory takes the env's keyword arguments (``layout=...`` at least) and builds it; it
    imports its optional libraries when called, so registering costs nothing.
    """


@hookspec
def register_executors(register: Register) -> None:
    """Register trial executors: what plays an evaluation's trials (``hrtml eval --executor``).

    The factory takes an ``hrtml_core.evaluation.executor.ExecutorOptions`` and builds an
    object following ``TrialExecutor`` (``run(pending, job)`` yields a ``TrialResult`` per
    trial as each finishes; ``close()``). It imports its engine when called, so registering
    costs nothing and a missing extra is one error.
    """


@hookspec
def register_commands(app: typer.Typer) -> None:
    """Add commands to the ``hrtml`` Typer app.

    Called once when the CLI starts, so a plugin's commands appear in ``hrtml --help``.
    Import heavy libraries inside the command body, not here, to keep startup fast.
    """
