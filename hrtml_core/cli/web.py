"""`hrtml play`, `hrtml study` and `hrtml replay`: the browser interface's commands.

Everything web-related is imported inside the command bodies, so `hrtml --help`
stays fast and a missing `web` extra is one line naming it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hrtml_core.cli.common import fail, plugin_manager

Host = Annotated[str, typer.Option(
    "--host", help="Address to bind; anything but loopback needs the printed token.")]
Port = Annotated[int, typer.Option("--port", help="Port (0: a free one).", min=0, max=65535)]
NoBrowser = Annotated[bool, typer.Option("--no-browser", help="Print the address only.")]


def _echo(text: str) -> None:
    typer.echo(text, err=text.startswith("warning"))


def play_command(
    ctx: typer.Context,
    layout: Annotated[str, typer.Option("--layout", "-l", help="A built-in name or a file.")]
    = "easy",
    mode: Annotated[str, typer.Option("--mode", "-m", help="Feedback mode.")] = "passive",
    llm: Annotated[str, typer.Option("--llm", help="Reasoning backend (rules, auto, ...).")]
    = "rules",
    planner: Annotated[str, typer.Option("--planner", help="Path planner.")] = "greedy-dfs",
    seconds: Annotated[float | None, typer.Option(
        "--seconds", help="Trial length. (default: the layout's own)")] = None,
    host: Host = "127.0.0.1",
    port: Port = 0,
    no_browser: NoBrowser = False,
    db: Annotated[Path, typer.Option("--db", help="The store the trials go into.")]
    = Path("hrtml-play.db"),
    judge: Annotated[bool, typer.Option(
        "--judge", help="Also ask the backend to judge subtask status each tick, as HRT-ML "
        "did (the kitchen's events decide; disagreements are logged).")] = False,
) -> None:
    """Play with the robot in the browser: kitchen on the left, communication on the right.

    Each browser tab plays its own trial, recorded in the store with the human
    marked as a person. Reload the page for a new trial.
    """
    from hrtml_core.errors import HrtmlError

    if seconds is not None and seconds <= 0:
        raise fail(ValueError(f"--seconds must be positive, not {seconds:g}"))
    try:
        from hrtml_core.web.app import play_server

        config, backend_line = play_server(plugin_manager(ctx), layout=layout, mode=mode,
                                           llm=llm, planner=planner, seconds=seconds,
                                           host=host, port=port, db=str(db), judge=judge)
        typer.echo(f"backend: {backend_line}", err=True)
        from hrtml_core.web.server import serve

        serve(config, open_browser=not no_browser, echo=_echo)
    except HrtmlError as error:
        raise fail(error) from None


def study_command(
    ctx: typer.Context,
    participant: Annotated[str | None, typer.Option(
        "--participant", "-p", help="The participant's id (seeds their trial order).")] = None,
    db: Annotated[Path, typer.Option("--db", help="The study's store.")]
    = Path("hrtml-study.db"),
    layouts: Annotated[str | None, typer.Option(
        "--layouts", help="Comma-separated layouts. (default: the protocol's)")] = None,
    modes: Annotated[str | None, typer.Option(
        "--modes", help="Comma-separated feedback modes. (default: the protocol's)")] = None,
    seconds: Annotated[float | None, typer.Option(
        "--seconds", help="Trial length. (default: the protocol's)")] = None,
    protocol: Annotated[Path | None, typer.Option(
        "--protocol", help="A protocol file (TOML). (default: the shipped one)")] = None,
    llm: Annotated[str, typer.Option("--llm", help="Reasoning backend.")] = "rules",
    list_: Annotated[bool, typer.Option("--list", help="List participants and progress.")]
    = False,
    host: Host = "127.0.0.1",
    port: Port = 0,
    no_browser: NoBrowser = False,
) -> None:
    """Run HRT-ML's study protocol in the browser for one participant (resumable).

    On-boarding and consent, demographics, the tutorial with each mode, every
    mode x layout trial in an order seeded by the participant's id with ratings
    after each, then the preferred agent per layout and an open question. Every
    answer is stored when given; run again with the same id to resume.
    """
    from hrtml_core.errors import HrtmlError

    try:
        from hrtml_core.web import study

        proto = study.load_protocol(plugin_manager(ctx), protocol, layouts=layouts,
                                    modes=modes, seconds=seconds)
        if list_:
            for line in study.list_lines(str(db), proto):
                typer.echo(line)
            return
        if not participant:
            raise fail(ValueError("--participant ID is required (or --list)"))
        from hrtml_core.web.app import study_server
        from hrtml_core.web.server import serve

        config, backend_line = study_server(plugin_manager(ctx), proto,
                                            participant=participant, db=str(db), llm=llm,
                                            host=host, port=port)
        typer.echo(f"backend: {backend_line}", err=True)
        serve(config, open_browser=not no_browser, echo=_echo)
    except HrtmlError as error:
        raise fail(error) from None


def replay_command(
    db: Annotated[Path, typer.Argument(help="An hrtml store (from play, study or eval).")],
    trial: Annotated[int | None, typer.Argument(help="Trial id. (default: the latest)")]
    = None,
    host: Host = "127.0.0.1",
    port: Port = 0,
    no_browser: NoBrowser = False,
) -> None:
    """Replay any recorded trial in the browser: play/pause, speed and a scrubber.

    The kitchen is re-stepped from the stored joint actions; messages and graph
    revisions come from the store.
    """
    from hrtml_core.errors import HrtmlError

    try:
        from hrtml_core.web.app import replay_server
        from hrtml_core.web.server import serve

        config = replay_server(str(db), trial, host=host, port=port)
        serve(config, open_browser=not no_browser, echo=_echo)
    except HrtmlError as error:
        raise fail(error) from None


def add_web_commands(app: typer.Typer) -> None:
    app.command("play")(play_command)
    app.command("study")(study_command)
    app.command("replay")(replay_command)
