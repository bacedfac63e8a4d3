"""What every command module shares: the plugin manager, the error exit, the common options.

Command modules import this module and nothing else from the CLI package, so the package
has no import cycles. It imports only Typer and the plugin machinery (no built-in plugin
is imported here), which keeps ``hrtml --help`` fast.
"""

from __future__ import annotations

from typing import Annotated, Any

import typer

from hrtml_core.plugins import HrtmlPluginManager, get_plugin_manager

EXIT_USER_ERROR = 2
"""The exit status of a user error (an unknown name, a bad file...)."""


EMPTY_LLM = "--llm is empty: give a backend (rules, local, auto, PROVIDER/MODEL, ...)"
"""The one error for an empty --llm, in every command that takes one."""

MAX_PARTICIPANTS = 10_000
MAX_WORKERS = 64


LOCAL_MODEL_BACKENDS = frozenset({"local", "local+rules"})
"""Backends that run a model in the worker's own process (llama.cpp): one worker by
default, since each would load its own copy and compete for the same cores."""


def one_model_per_worker(llm: str, pm: Any) -> bool:
    """Whether `--llm` runs its own model in every worker (then the default is one)."""
    from hrtml_core.reasoning.select import choose

    return choose(llm, pm).name in LOCAL_MODEL_BACKENDS


def bad_trial_options(participants: int, seconds: float | None, workers: int | None,
                      llm: str) -> str | None:
    """What is wrong with the options every command that plays trials has (eval,
    calibrate), in one line (None: nothing): the same bounds and words everywhere."""
    import math

    from hrtml_core.kitchen.layout import MAX_TRIAL_SECONDS

    if not 1 <= participants <= MAX_PARTICIPANTS:
        return f"--participants must be 1 to {MAX_PARTICIPANTS}, not {participants}"
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        return f"--workers must be 1 to {MAX_WORKERS}, not {workers}"
    if not llm.strip():
        return EMPTY_LLM
    if seconds is not None and not (math.isfinite(seconds)
                                    and 0 < seconds <= MAX_TRIAL_SECONDS):
        return f"--seconds must be a number above 0 and at most {MAX_TRIAL_SECONDS:g}, " \
               f"not {seconds:g}"
    return None


def too_short(seconds: float | None, layout_names: list[str]) -> str | None:
    """A trial length shorter than one tick of a layout plays nothing: say so."""
    if seconds is None:
        return None
    from hrtml_core.kitchen.layout_files import load_layout

    for name in layout_names:
        tick = load_layout(name).trial.tick_seconds
        if round(seconds / tick) < 1:
            return f"--seconds {seconds:g} is shorter than one tick of {name!r} ({tick:g} s)"
    return None


def plugin_manager(ctx: typer.Context) -> HrtmlPluginManager:
    """The process's plugin manager: the one :func:`hrtml_core.cli.main` built (``ctx.obj``).

    An app invoked without one (``CliRunner().invoke(make_app(), ...)``) gets one built here,
    once per invocation, and kept on the root context for the other commands of the run.
    """
    root = ctx.find_root()
    if not isinstance(root.obj, HrtmlPluginManager):
        root.obj = get_plugin_manager()
    return root.obj


def fail(error: object) -> typer.Exit:
    """Print ``error: <error>`` as one line on stderr; return the exit (status 2) to raise.

    ``raise fail(exc) from None`` in a command; :func:`hrtml_core.cli.main` uses it for
    every :class:`~hrtml_core.errors.HrtmlError` a command lets through.
    """
    from hrtml_core.text import printable

    typer.echo(printable(f"error: {error}").replace("\n", " "), err=True)
    return typer.Exit(EXIT_USER_ERROR)


LlmOpt = Annotated[str, typer.Option(
    "--llm", help="rules, local, local:PATH.gguf, replay:DB, PROVIDER/MODEL or auto.")]
LayoutOpt = Annotated[str, typer.Option("--layout", "-l", help="A built-in name or a file.")]
PromptsOpt = Annotated[str | None, typer.Option(
    "--prompts", help="A registered prompt set or a folder (default: the built-in set).")]
QueryOpt = Annotated[int, typer.Option(
    "--query-type", "-q", min=1, max=3,
    help="For revise_graph: the query type (1 structure, 2 preference, 3 temporary).")]


__all__ = [
    "EMPTY_LLM",
    "EXIT_USER_ERROR",
    "LOCAL_MODEL_BACKENDS",
    "MAX_PARTICIPANTS",
    "MAX_WORKERS",
    "LayoutOpt",
    "LlmOpt",
    "PromptsOpt",
    "QueryOpt",
    "bad_trial_options",
    "fail",
    "one_model_per_worker",
    "plugin_manager",
    "too_short",
]
