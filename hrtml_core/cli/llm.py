"""`hrtml llm ...`: which backend a --llm value picks, and whether it works end to end.

`llm check` builds its requests from a layout's start state with the standard subtask
graph (`hrtml_core.reasoning.samples`), so what it sends is what a session would send.
"""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

from hrtml_core.cli.common import (
    EMPTY_LLM,
    LayoutOpt,
    LlmOpt,
    PromptsOpt,
    QueryOpt,
    fail,
    plugin_manager,
)

llm_app = typer.Typer(help="Reasoning backends: which one --llm picks, and whether it works.",
                      no_args_is_help=True)


@llm_app.command("which")
def llm_which(ctx: typer.Context, llm: LlmOpt = "auto") -> None:
    """Say which backend a --llm value picks, and why (useful for auto)."""
    from hrtml_core.errors import HrtmlError
    from hrtml_core.reasoning.select import describe_choice

    try:
        typer.echo(describe_choice(llm, plugin_manager(ctx)))
    except HrtmlError as error:
        raise fail(error) from None


@llm_app.command("check")
def llm_check(
    ctx: typer.Context,
    llm: LlmOpt = "auto",
    layout: LayoutOpt = "easy",
    prompts: PromptsOpt = None,
    query_type: QueryOpt = 1,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list, one row per kind.")]
    = False,
) -> None:
    """Send one request of each kind through the full call path and report on each.

    Every request goes through validation (pydantic, then the game), retries and the
    fallback, exactly as in a session. Exits with status 0 only when every kind got a
    valid answer from the backend itself, without falling back.
    """
    from hrtml_core.errors import HrtmlError
    from hrtml_core.reasoning.caller import Reasoner
    from hrtml_core.reasoning.prompts import make_renderer, resolve_prompt_set
    from hrtml_core.reasoning.requests import RequestKind
    from hrtml_core.reasoning.samples import sample_situation
    from hrtml_core.reasoning.select import choose, prompts_for, resolve_backend

    if not llm.strip():
        raise fail(EMPTY_LLM)
    pm = plugin_manager(ctx)
    try:  # a bad value, a missing key, extra or model file: one error line, as in eval
        choice = choose(llm, pm)
        backend = resolve_backend(choice, pm)
        backend.check_ready()
        prompt_set = resolve_prompt_set(prompts_for(prompts, backend), pm)
    except HrtmlError as error:
        raise fail(error) from None
    rules = pm.registry("llm_backend").get("rules")()
    reasoner = Reasoner(backend, fallback=rules, render=make_renderer(prompt_set))
    if not as_json:
        typer.echo(f"backend {choice.describe()}; prompts {prompt_set.name}; layout {layout}")
    rows = []
    try:
        for kind in RequestKind:
            result = reasoner.call(kind, sample_situation(kind, layout, query_type))
            rec = result.record
            row = {
                "kind": kind.value,
                "valid": rec.outcome == "ok" and not rec.fallback,
                "fallback": rec.fallback,
                "answered_by": "rules (fallback)" if rec.fallback else rec.backend,
                "latency_ms": round(rec.latency_ms, 1),
                "tokens_in": rec.tokens_in,
                "tokens_out": rec.tokens_out,
                "attempts": rec.attempts,
                "outcome": rec.outcome,
                "error": rec.error,
                "answer": json.loads(rec.response_json),
            }
            rows.append(row)
            if not as_json:
                _print_row(row)
    finally:
        reasoner.close()
    if as_json:
        typer.echo(json.dumps(rows, indent=2))
    else:
        good = sum(r["valid"] for r in rows)
        typer.echo(f"{good}/{len(rows)} kinds answered validly without fallback")
    if not all(r["valid"] for r in rows):
        raise typer.Exit(1)


def _print_row(row: dict[str, Any]) -> None:
    mark = "ok  " if row["valid"] else "FAIL"
    how = "fallback (rules)" if row["fallback"] else f"{row['outcome']} ({row['answered_by']})"
    typer.echo(f"{mark} {row['kind']:<17} {row['latency_ms']:>9.1f} ms  "
               f"{row['tokens_in']:>5} in {row['tokens_out']:>5} out  "
               f"{row['attempts']} attempt(s), {how}")
    if row["error"]:
        typer.echo(f"     problems: {row['error'][:300]}")
    typer.echo("     answer: " + json.dumps(row["answer"])[:400])
