"""The ``hrtml`` command line (Typer).

Startup stays fast: this module imports only Typer, the plugin machinery and small CLI
modules; commands import what they need inside their bodies. Plugins add commands through
the ``register_commands(app)`` hook, called once by :func:`main`.
"""

from __future__ import annotations

import json
import sys
import warnings
import weakref
from typing import Annotated, Any

import typer

from hrtml_core import __version__
from hrtml_core.cli_chat import chat_command
from hrtml_core.cli_layouts import layouts_app
from hrtml_core.cli_llm import llm_app, prompts_app
from hrtml_core.errors import HrtmlError
from hrtml_core.plugins import (
    BUILT_IN,
    HrtmlPluginManager,
    PluginWarning,
    all_entries,
    get_plugin_manager,
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"hrtml {__version__}")
        raise typer.Exit()


def _plugin_manager(ctx: typer.Context) -> HrtmlPluginManager:
    """The manager :func:`main` built (passed as ``ctx.obj``), or a fresh one."""
    obj = ctx.find_root().obj
    if isinstance(obj, HrtmlPluginManager):
        return obj
    pm = get_plugin_manager()
    ctx.find_root().obj = pm
    return pm


def plugins_command(
    ctx: typer.Context,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print a JSON list of {kind, name, origin}.")
    ] = False,
) -> None:
    """List every registered plugin: its kind, name and origin (built-in or distribution)."""
    entries = all_entries(_plugin_manager(ctx))
    if as_json:
        rows = [{"kind": e.kind, "name": e.name, "origin": e.origin} for e in entries]
        typer.echo(json.dumps(rows, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table("kind", "name", "origin", title="hrtml plugins")
    for e in entries:
        table.add_row(e.kind, e.name, e.origin if e.origin != BUILT_IN else f"[dim]{e.origin}")
    Console().print(table)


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

    new_app.command("plugins")(plugins_command)
    new_app.command("chat")(chat_command)

    # --- Other built-in commands and sub-apps go here (play, eval, study, report, ...) ---
    from hrtml_core.cli_eval import eval_command, report_command
    new_app.command("eval")(eval_command)
    new_app.command("report")(report_command)
    from hrtml_core.cli_web import add_web_commands
    add_web_commands(new_app)
    if layouts_app is not None:
        new_app.add_typer(layouts_app, name="layouts")
    new_app.add_typer(llm_app, name="llm")
    new_app.add_typer(prompts_app, name="prompts")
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
    """Console-script entry point: load plugins, run the app, report user errors briefly."""
    previous, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        pm = get_plugin_manager()
        add_plugin_commands(app, pm)
        app(args=argv, prog_name="hrtml", obj=pm)
    except HrtmlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":
    main()
