"""`hrtml prompts ...`: list the prompt sets, check a folder, show a rendered prompt.

`prompts show` renders on a layout's start state with the standard subtask graph
(`hrtml_core.reasoning.samples`), so what it shows is what a session would send.
"""

from __future__ import annotations

import json
from typing import Annotated

import typer

from hrtml_core.cli.common import LayoutOpt, PromptsOpt, QueryOpt, plugin_manager

prompts_app = typer.Typer(help="Prompt sets: list them, check a folder, show a rendered prompt.",
                          no_args_is_help=True)


@prompts_app.command("list")
def prompts_list(ctx: typer.Context) -> None:
    """List the registered prompt sets and the templates a set must have."""
    from hrtml_core.reasoning.prompts import TEMPLATE_NAMES

    for entry in plugin_manager(ctx).registry("prompt_set").entries():
        typer.echo(f"{entry.name}  ({entry.origin})")
    typer.echo("templates: " + ", ".join(TEMPLATE_NAMES))


@prompts_app.command("check")
def prompts_check(
    ctx: typer.Context,
    prompts: Annotated[str, typer.Argument(help="A registered prompt set or a folder.")],
) -> None:
    """Load and validate a prompt set; errors name the file and line."""
    from hrtml_core.reasoning.prompts import resolve_prompt_set

    ps = resolve_prompt_set(prompts, plugin_manager(ctx))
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
    from hrtml_core.errors import HrtmlError
    from hrtml_core.reasoning.context import build_context
    from hrtml_core.reasoning.prompts import TEMPLATE_NAMES, resolve_prompt_set, template_name
    from hrtml_core.reasoning.requests import RequestKind
    from hrtml_core.reasoning.samples import sample_situation

    kinds = {k.value: k for k in RequestKind}
    if kind in kinds:
        request_kind = kinds[kind]
    elif kind in TEMPLATE_NAMES and kind.startswith("revise_graph_"):
        request_kind, query_type = RequestKind.REVISE, int(kind.rsplit("_", 1)[1])
    else:
        raise HrtmlError(f"unknown kind {kind!r}; kinds: {', '.join(kinds)}; templates: "
                         + ", ".join(TEMPLATE_NAMES))
    ps = resolve_prompt_set(prompts, plugin_manager(ctx))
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

