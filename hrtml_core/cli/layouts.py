"""`hrtml layouts`: list the built-in kitchens and show one with its position ids."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from hrtml_core.kitchen.layout import Layout

layouts_app = typer.Typer(
    help="List the built-in kitchens, or show one (a name or a .toml/.layout path).",
    invoke_without_command=True,
    no_args_is_help=False,
)


def layout_summary(layout: Layout) -> dict[str, Any]:
    """The JSON form of a layout: size, fluency, critical cells, positions, orders."""
    from hrtml_core.kitchen.fluency import critical_cells, fluency

    return {
        "name": layout.name,
        "width": layout.width,
        "height": layout.height,
        "fluency": round(fluency(layout), 4),
        "critical_cells": [list(c) for c in critical_cells(layout)],
        "positions": [
            {"id": p.id, "x": p.x, "y": p.y, "tile": p.tile.value, "kind": p.kind}
            for p in layout.positions
        ],
        "orders": [
            {"ingredients": list(o.ingredients), "value": o.value, "bonus": o.bonus}
            for o in layout.orders
        ],
        "robot_start": layout.robot + 1,
        "trial_seconds": layout.trial.seconds,
        "tick_seconds": layout.trial.tick_seconds,
        "ticks": layout.trial.ticks,
        "rules": layout.rules.model_dump(mode="json", exclude={"recipe_cook_times"}),
    }


def _orders_text(layout: Layout) -> str:
    return "; ".join(
        f"{o.describe()} ({o.value}{' bonus' if o.bonus else ''})" for o in layout.orders
    )


@layouts_app.callback()
def list_layouts(
    ctx: typer.Context,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the built-in layouts: name, size, fluency and orders."""
    if ctx.invoked_subcommand is not None:
        return
    from hrtml_core.kitchen.fluency import fluency
    from hrtml_core.kitchen.layout_files import builtin_layout_names, load_layout

    layouts = [load_layout(name) for name in builtin_layout_names()]
    if as_json:
        rows = [{k: v for k, v in layout_summary(lay).items()
                 if k in ("name", "width", "height", "fluency", "orders")} for lay in layouts]
        typer.echo(json.dumps(rows, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="Built-in layouts")
    for col in ("name", "size", "fluency", "orders", "trial"):
        table.add_column(col)
    for lay in layouts:
        table.add_row(lay.name, f"{lay.width}x{lay.height}", f"{fluency(lay):.2%}",
                      _orders_text(lay), f"{lay.trial.seconds:g} s ({lay.trial.ticks} ticks)")
    Console().print(table)


@layouts_app.command("show")
def show_layout(
    layout: Annotated[str, typer.Argument(help="A built-in name or a .toml/.layout file.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a picture.")] = False,
) -> None:
    """Render a layout with its position ids and critical cells."""
    from hrtml_core.kitchen.fluency import critical_cells, fluency
    from hrtml_core.kitchen.layout_files import load_layout
    from hrtml_core.kitchen.render import render_layout
    from hrtml_core.text import printable

    lay = load_layout(layout)
    if as_json:
        typer.echo(json.dumps(layout_summary(lay), indent=2))
        return
    crit = critical_cells(lay)
    # The name and description come from the file: printed without escape sequences.
    typer.echo(printable(f"{lay.name}: {lay.width}x{lay.height}, fluency {fluency(lay):.2%} "
                         f"({len(crit)} critical of {len(lay.free_cells)} free cells)"))
    if lay.description:
        typer.echo(printable(lay.description))
    typer.echo("")
    typer.echo(render_layout(lay, crit))
    typer.echo("")
    typer.echo(f"orders ({lay.rules.order_mode}): {_orders_text(lay)}")
    typer.echo(f"trial: {lay.trial.seconds:g} s of {lay.trial.tick_seconds:g} s ticks "
               f"({lay.trial.ticks} ticks); pots hold {lay.rules.pot_capacity}; "
               f"partial credit {'on' if lay.rules.partial_credit else 'off'}")
    typer.echo("positions: " + ", ".join(f"{p.id} {p.kind} {p.cell}" for p in lay.positions))
    if lay.start is not None:
        from hrtml_core.kitchen.render import render_state
        from hrtml_core.kitchen.rules import Kitchen

        typer.echo("")
        typer.echo("start state (objects placed):")
        typer.echo(render_state(lay, Kitchen(lay).reset()))
