"""Example hrtml plugin: a planner, a feedback mode and a CLI command, registered through hooks."""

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


class QuietMode:
    """A feedback mode following ``hrtml_core.framework.feedback.FeedbackMode``.

    The human may chat and the robot answers, but it never starts a conversation
    and never shows instructions: passive, written by a third party.
    """

    name = "example-quiet"

    def __init__(self, every_seconds: float = 20.0) -> None:
        self.every_seconds = every_seconds  # the factory argument every mode takes

    def current(self) -> str:
        return self.name

    def human_can_chat(self) -> bool:
        return True

    def wants_suggestion(self, view: Any) -> bool:
        return False

    def shows_instruction(self, view: Any) -> bool:
        return False

    def observe(self, view: Any) -> None:
        return None


@hookimpl
def register_feedback_modes(register: Register) -> None:
    register(QuietMode.name, QuietMode)


@hookimpl
def register_commands(app: typer.Typer) -> None:
    @app.command("example-hello")
    def example_hello(name: str = typer.Option("world", help="Who to greet.")) -> None:
        """Say hello (a command added by hrtml-example-plugin)."""
        typer.echo(f"hello, {name}, from hrtml-example-plugin")
