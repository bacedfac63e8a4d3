"""`hrtml llm ...` (check a backend end to end) and `hrtml prompts ...` (see and check prompts).

Both build their requests from a layout's start state with the standard subtask graph
(`hrtml_prompts.samples`), so what they show is what a session would send.
"""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

llm_app = typer.Typer(help="Reasoning backends: which one --llm picks, and whether it works.",
                      no_args_is_help=True)
prompts_app = typer.Typer(help="Prompt sets: list them, check a folder, show a rendered prompt.",
                          no_args_is_help=True)

LlmOpt = Annotated[str, typer.Option(
    "--llm", help="rules, local, local:PATH.gguf, replay:DB, PROVIDER/MODEL or auto.")]
LayoutOpt = Annotated[str, typer.Option("--layout", "-l", help="A built-in name or a file.")]
PromptsOpt = Annotated[str | None, typer.Option(
    "--prompts", help="A registered prompt set or a folder (default: the built-in set).")]
QueryOpt = Annotated[int, typer.Option(
    "--query-type", "-q", min=1, max=3,
    help="For revise_graph: the query type (1 structure, 2 preference, 3 temporary).")]


def _pm(ctx: typer.Context) -> Any:
    from hrtml_core.cli import _plugin_manager

    return _plugin_manager(ctx)


# ------------------------------------------------------------------ llm ----

@llm_app.command("which")
def llm_which(ctx: typer.Context, llm: LlmOpt = "auto") -> None:
    """Say which backend a --llm value picks, and why (useful for auto)."""
    from hrtml_core.reasoning.select import describe_choice

    typer.echo(describe_choice(llm, _pm(ctx)))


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
    from hrtml_prompts import make_renderer, resolve_prompt_set
    from hrtml_prompts.samples import sample_situation

    from hrtml_core.plugins import registry
    from hrtml_core.reasoning.caller import Reasoner
    from hrtml_core.reasoning.requests import RequestKind
    from hrtml_core.reasoning.select import choose, resolve_backend

    pm = _pm(ctx)
    choice = choose(llm, pm)
    backend = resolve_backend(llm, pm)
    prompt_set = resolve_prompt_set(prompts, pm)
    rules = registry("llm_backend", pm).get("rules")()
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
    how = "fallback (rules)" if row["fallback"] else row["outcome"]
    typer.echo(f"{mark} {row['kind']:<17} {row['latency_ms']:>9.1f} ms  "
               f"{row['tokens_in']:>5} in {row['tokens_out']:>5} out  "
               f"{row['attempts']} attempt(s), {how}")
    if row["error"]:
        typer.echo(f"     problems: {row['error'][:300]}")
    typer.echo("     answer: " + json.dumps(row["answer"])[:400])


# -------------------------------------------------------------- prompts ----

@prompts_app.command("list")
def prompts_list(ctx: typer.Context) -> None:
    """List the registered prompt sets and the templates a set must have."""
    from hrtml_prompts import TEMPLATE_NAMES

    from hrtml_core.plugins import registry

    for entry in registry("prompt_set", _pm(ctx)).entries():
        typer.echo(f"{entry.name}  ({entry.origin})")
    typer.echo("templates: " + ", ".join(TEMPLATE_NAMES))


@prompts_app.command("check")
def prompts_check(
    ctx: typer.Context,
    prompts: Annotated[str, typer.Argument(help="A registered prompt set or a folder.")],
) -> None:
    """Load and validate a prompt set; errors name the file and line."""
    from hrtml_prompts import resolve_prompt_set

    ps = resolve_prompt_set(prompts, _pm(ctx))
    typer.echo(f"{ps.name}: {len(ps.templates)} templates, {len(ps.partials)} partials, ok "
               f"({ps.path})")


@prompts_app.command("show")
def prompts_show(
    ctx: typer.Context,
    kind: Annotated[str, typer.Argument(
        help="A request kind (generate_graph, classify_message, revise_graph, suggest, "
             "assign, judge_status) or a template name (revise_graph_2).")],
    layout: LayoutOpt = "easy",
    prompts: PromptsOpt = None,
    query_type: QueryOpt = 1,
    as_json: Annotated[bool, typer.Option("--json", help="Print the messages as JSON.")]
    = False,
) -> None:
    """Print the prompt a request of KIND would send, rendered on a layout's start state."""
    from hrtml_prompts import TEMPLATE_NAMES, resolve_prompt_set, template_name
    from hrtml_prompts.samples import sample_situation

    from hrtml_core.errors import HrtmlError
    from hrtml_core.reasoning.context import build_context
    from hrtml_core.reasoning.requests import RequestKind

    kinds = {k.value: k for k in RequestKind}
    if kind in kinds:
        request_kind = kinds[kind]
    elif kind in TEMPLATE_NAMES and kind.startswith("revise_graph_"):
        request_kind, query_type = RequestKind.REVISE, int(kind.rsplit("_", 1)[1])
    else:
        raise HrtmlError(f"unknown kind {kind!r}; kinds: {', '.join(kinds)}; templates: "
                         + ", ".join(TEMPLATE_NAMES))
    ps = resolve_prompt_set(prompts, _pm(ctx))
    context = build_context(request_kind, sample_situation(request_kind, layout, query_type))
    messages = ps.render(request_kind, context)
    if as_json:
        typer.echo(json.dumps(messages, indent=2))
        return
    tname = template_name(request_kind, context.query_type)
    typer.echo(f"# prompt set {ps.name}, template {tname} "
               f"({ps.templates[tname].path}), layout {layout}")
    for m in messages:
        typer.echo(f"----- {m['role']} -----")
        typer.echo(m["content"])


__all__ = ["llm_app", "prompts_app"]
