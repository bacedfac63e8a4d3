"""`hrtml chat`: talk to the Coordinator outside a game, to see what the robot understood."""

from __future__ import annotations

import json
import sys
from typing import Annotated, Any

import typer

from hrtml_core.cli.common import LayoutOpt, fail, plugin_manager


def _exchange(session: Any, text: str) -> dict[str, Any]:
    """Send one message through a live session's Coordinator; report what changed and
    who answered each call it made (the backend, or the rules fallback in its place)."""
    from hrtml_core.reasoning.caller import who_answered

    calls: list[Any] = []
    coordinator = session.coordinator
    record = coordinator.record
    coordinator.record = lambda rec: (calls.append(rec), record(rec))
    before = coordinator.graph.to_json()
    try:
        reply = session.say(text)
    finally:
        coordinator.record = record
    return {
        "query_type": reply.query_type if reply else None,
        "reply": reply.text if reply else "",
        "reply_kind": reply.kind if reply else "",
        "awaiting_answer": bool(reply and reply.awaiting),
        "graph_before": before,
        "graph_after": coordinator.graph.to_json(),
        "changes": list(reply.changes) if reply else [],
        "who_answered": who_answered(calls),
        "answered_by": [{"kind": c.kind, "backend": c.backend, "fallback": c.fallback,
                         "outcome": c.outcome, "latency_ms": round(c.latency_ms, 1)}
                        for c in calls],
    }


def chat_command(
    ctx: typer.Context,
    layout: LayoutOpt = "easy",
    llm: Annotated[str, typer.Option("--llm", help="Reasoning backend.")] = "rules",
    message: Annotated[list[str] | None, typer.Option(
        "--message", "-m", help="Send this message (repeat for a conversation) and exit.")]
    = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON per message.")] = False,
) -> None:
    """Talk to the robot's Coordinator about the plan, without playing.

    Each message is classified (1 structure, 2 preference, 3 temporary, 0 unsure),
    the subtask graph revised, and the robot's reply printed. Without --message,
    a prompt reads messages until an empty line or end of input.
    """
    from hrtml_core.errors import HrtmlError
    from hrtml_core.framework.humans import ScriptedHuman
    from hrtml_core.framework.session import Session, SessionConfig
    from hrtml_core.reasoning.select import AUTO, choose, resolve_backend
    from hrtml_core.text import clean_message, printable

    texts = [clean_message(m) for m in message or []]
    for number, text in enumerate(texts, 1):
        if not text:
            raise fail(f"--message {number} is empty: say something for the robot to read")
    pm = plugin_manager(ctx)
    choice = choose(llm, pm)  # resolved once; the session gets the backend built from it
    if choice.spec == AUTO:
        typer.echo(f"backend: {choice.describe()}", err=True)

    try:
        session = Session(SessionConfig(layout=layout, mode="passive", backend=choice.value),
                          ScriptedHuman(), pm=pm, backend=resolve_backend(choice, pm))
        session.start()  # checks the backend first: a missing extra or model is one error
    except HrtmlError as error:
        raise fail(error) from None

    def show(result: dict[str, Any]) -> None:
        if as_json:  # JSON escapes every control character: nothing reaches the terminal raw
            typer.echo(json.dumps(result, indent=2))
            return
        kind = {0: "unsure", 1: "structure change", 2: "preference", 3: "temporary subtask"}
        label = "answer" if result["reply_kind"] == "answer" else \
            kind.get(result["query_type"], "answer")  # "what now?" is answered, not unsure
        typer.echo(printable(f"robot ({label}): "
                             f"{result['reply']}"))
        for line in result["changes"]:
            typer.echo(printable(f"  changed: {line}"))
        if result["answered_by"]:
            typer.echo(printable(f"  answered by: {result['who_answered']}"))

    if texts:
        for text in texts:
            show(_exchange(session, text))
        return
    interactive = sys.stdin.isatty()
    if interactive:
        typer.echo(printable(f"Chatting with the robot on {session.layout.name} "
                             f"({session.coordinator.graph.order.describe()}). "
                             "Empty line to stop."))
        typer.echo(printable(session.coordinator.graph.to_text()))
    while True:
        try:
            text = input("you: " if interactive else "")
        except EOFError:
            break
        text = clean_message(text)
        if not text:
            break
        show(_exchange(session, text))
