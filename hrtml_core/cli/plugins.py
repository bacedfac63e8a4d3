"""`hrtml plugins`: every registered plugin, its kind, name and origin."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from hrtml_core.cli.common import plugin_manager


def plugins_command(
    ctx: typer.Context,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print a JSON list of {kind, name, origin}.")
    ] = False,
) -> None:
    """List every registered plugin: its kind, name and origin (built-in or distribution)."""
    from hrtml_core.plugins import BUILT_IN

    entries = plugin_manager(ctx).all_entries()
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
