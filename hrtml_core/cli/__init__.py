"""The ``hrtml`` command line (Typer): the app, its entry point, and where commands are added.

One module per command group (``plugins``, ``chat``, ``layouts``, ``llm``, ``prompts``,
``eval`` with ``report``); :mod:`hrtml_core.cli.common` holds what they share (the plugin
manager from the Typer context, the ``error: ...`` exit). Command modules import only
``common`` from this package, and this module imports them only inside
:func:`add_builtin_commands`, so there are no import cycles.

Startup stays fast: these modules import only Typer and the plugin machinery at their top;
commands import what they need inside their bodies. :func:`main` builds the process's one
plugin manager, lets plugins add their commands (the ``register_commands(app)`` hook) and
hands the manager to every command as the Typer context's ``obj``.
"""

from __future__ import annotations

import sys
import warnings
import weakref
from typing import Annotated, Any

import typer

from hrtml_core import __version__
from hrtml_core.cli.common import fail
from hrtml_core.errors import HrtmlError
from hrtml_core.plugins import BUILT_IN, HrtmlPluginManager, PluginWarning, get_plugin_manager


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"hrtml {__version__}")
        raise typer.Exit()


def add_builtin_commands(target: typer.Typer) -> None:
    """Add hrtml's own commands to ``target``.

    A new command group is a module of this package (importing only Typer and
    ``hrtml_core.cli.common`` at its top) plus a line here.
    """
    from hrtml_core.cli import calibrate, chat, layouts, llm, plugins, prompts, store, web
    from hrtml_core.cli import eval as eval_commands

    target.command("plugins")(plugins.plugins_command)
    target.command("chat")(chat.chat_command)
    target.command("eval")(eval_commands.eval_command)
    target.command("report")(eval_commands.report_command)
    target.command("calibrate")(calibrate.calibrate_command)
    target.add_typer(layouts.layouts_app, name="layouts")
    target.add_typer(llm.llm_app, name="llm")
    target.add_typer(prompts.prompts_app, name="prompts")
    target.add_typer(store.store_app, name="store")
    web.add_web_commands(target)
    # --- New built-in command groups go here ---


def make_app() -> typer.Typer:
    """A new app with the built-in commands (no plugin commands: see add_plugin_commands)."""
    new_app = typer.Typer(
        name="hrtml",
        help="Human-robot teaming with language feedback in an Overcooked-style kitchen.",
        no_args_is_help=True,
        pretty_exceptions_show_locals=False,
    )

    @new_app.callback()
    def _root(
        version: Annotated[
            bool,
            typer.Option("--version", help="Print the version and exit.",
                         callback=_version_callback, is_eager=True),
        ] = False,
    ) -> None:
        """Human-robot teaming with language feedback in an Overcooked-style kitchen."""

    add_builtin_commands(new_app)
    return new_app


_apps_with_plugin_commands: weakref.WeakSet[typer.Typer] = weakref.WeakSet()


def add_plugin_commands(target: typer.Typer, pm: HrtmlPluginManager) -> None:
    """Let every plugin add its commands to ``target``, once per app.

    A third-party plugin whose hook fails is skipped with a warning, like a plugin that
    fails to load.
    """
    if target in _apps_with_plugin_commands:
        return
    _apps_with_plugin_commands.add(target)
    for impl in pm.hook.register_commands.get_hookimpls():
        if impl.hookwrapper or impl.wrapper:
            continue
        origin = pm.origin(impl.plugin_name)
        try:
            impl.function(**{arg: target for arg in impl.argnames})
        except Exception as exc:
            if origin == BUILT_IN:
                raise
            warnings.warn(
                f"hrtml plugin {impl.plugin_name!r} ({origin}) failed in register_commands "
                f"and was skipped: {type(exc).__name__}: {exc}",
                PluginWarning,
                stacklevel=2,
            )


app = make_app()

_python_showwarning = warnings.showwarning


def _show_warning(message: Warning | str, category: type[Warning], filename: str,
                  lineno: int, file: Any = None, line: str | None = None) -> None:
    """Plugin warnings as one plain line; anything else as Python would print it."""
    if issubclass(category, PluginWarning):
        print(f"warning: {message}", file=sys.stderr)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: build the plugin manager, run the app, report user errors.

    The manager built here is the process's only one: commands get it from the Typer
    context (:func:`hrtml_core.cli.common.plugin_manager`) and pass it down.
    """
    previous, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        pm = get_plugin_manager()
        add_plugin_commands(app, pm)
        app(args=argv, prog_name="hrtml", obj=pm)
    except HrtmlError as exc:
        sys.exit(fail(exc).exit_code)
    finally:
        warnings.showwarning = previous


__all__ = ["add_builtin_commands", "add_plugin_commands", "app", "main", "make_app"]
