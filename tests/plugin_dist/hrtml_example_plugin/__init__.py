"""Example hrtml plugin: one planner and one CLI command, registered through hooks."""

from __future__ import annotations

from typing import Any

import typer

from hrtml_core.hookspecs import Register, hookimpl


class StraightPlanner:
    """A planner following ``hrtml_core.planning.protocol.Planner`` that never finds a path.

    It is the smallest object a host can build and call; ``None`` means "unreachable".
    """

    name = "example-straight"

    def plan(
        self,
        layout: Any,
        start: tuple[int, int],
        facing: tuple[int, int],
        target: int,
        avoid: tuple[int, int] | None = None,
    ) -> None:
        return None

    def cost(
        self,
        layout: Any,
        start: tuple[int, int],
        facing: tuple[int, int],
        target: int,
        avoid: tuple[int, int] | None = None,
    ) -> int | None:
        return None


@hookimpl
def register_planners(register: Register) -> None:
    register(StraightPlanner.name, StraightPlanner)


@hookimpl
def register_commands(app: typer.Typer) -> None:
    @app.command("example-hello")
    def example_hello(name: str = typer.Option("world", help="Who to greet.")) -> None:
        """Say hello (a command added by hrtml-example-plugin)."""
        typer.echo(f"hello, {name}, from hrtml-example-plugin")
