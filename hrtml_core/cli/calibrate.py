"""`hrtml calibrate`: fit the simulated population to HRT-ML's published figures.

Plays the study's design (easy, medium, hard x the four agents x participants,
60-s trials, `--llm degraded:rules` by default) for each candidate population,
keeps the one closest to the paper's figures on the fit seed, then plays it
once more on a validation seed, and prints target against simulation for every
figure. The fitted population is written as a population file (with the fit's
record in it), usable as `hrtml eval --population FILE`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from hrtml_core.cli.common import (
    MAX_PARTICIPANTS,
    bad_trial_options,
    fail,
    one_model_per_worker,
    plugin_manager,
    too_short,
)

MAX_BUDGET = 10_000


def _bad_option(out: Path, budget: int, participants: int, validate_participants: int,
                seconds: float | None, workers: int | None, llm: str) -> str | None:
    """What is wrong with the options, in one line (None: nothing), as `hrtml eval` says
    it (the same bounds for the options both have), before any evaluation starts."""
    if not str(out).strip() or out.is_dir():  # Path("") is "."
        return f"--out {str(out).strip() or repr('')} is a folder: give a file for the " \
               "fitted population"
    if not 1 <= budget <= MAX_BUDGET:
        return f"--budget must be 1 to {MAX_BUDGET}, not {budget}"
    if not 1 <= validate_participants <= MAX_PARTICIPANTS:
        return (f"--validate-participants must be 1 to {MAX_PARTICIPANTS}, "
                f"not {validate_participants}")
    return bad_trial_options(participants, seconds, workers, llm)


def calibrate_command(
    ctx: typer.Context,
    out: Annotated[Path, typer.Option(
        "--out", "-o", help="Where to write the fitted population (JSON).")]
    = Path("population-fitted.json"),
    start: Annotated[Path | None, typer.Option(
        "--start", help="Population file to start from. (default: the model's own)")] = None,
    humans: Annotated[str, typer.Option("--humans", help="The human model.")] = "sim",
    budget: Annotated[int, typer.Option(
        "--budget", help="Evaluations of the whole design the fit may spend.")] = 40,
    participants: Annotated[int, typer.Option(
        "--participants", help="Simulated participants per evaluation.")] = 32,
    seed: Annotated[int, typer.Option("--seed", help="The seed the fit uses.")] = 0,
    validate_seed: Annotated[int, typer.Option(
        "--validate-seed", help="A seed the fit never sees, to check the result on.")] = 1,
    validate_participants: Annotated[int, typer.Option(
        "--validate-participants", help="Participants on the validation seed "
        "(the study had 16).")] = 16,
    llm: Annotated[str, typer.Option(
        "--llm", help="The robot's reasoning backend, as in the study.")] = "degraded:rules",
    knobs: Annotated[str | None, typer.Option(
        "--knobs", help="What to fit, e.g. skill.mean,pace.median=0.3:1.2 "
        "(default: skill, knowledge, trust, pace, reading, initiative, learning).")] = None,
    seconds: Annotated[float | None, typer.Option(
        "--seconds", help="Trial length. (default: the layouts' own, 60 s)")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Worker processes. (default: the number of CPUs; 1 for --llm local "
        "and local+rules, which run a model in each worker)")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q")] = False,
) -> None:
    """Fit the population's parameter distributions to the study's published figures."""
    from hrtml_core.errors import HrtmlError
    from hrtml_core.evaluation import calibrate as cal
    from hrtml_core.evaluation.plan import check_names
    from hrtml_core.evaluation.population import (
        PopulationError,
        load_population,
        save_population,
    )
    from hrtml_core.evaluation.run import default_workers

    problem = _bad_option(out, budget, participants, validate_participants, seconds,
                          workers, llm)
    if problem:
        raise fail(problem)
    pm = plugin_manager(ctx)
    targets = cal.load_targets()
    try:
        short = too_short(seconds, list(targets.layouts))
        if short:
            raise fail(short)
        check_names(targets.layouts, cal.AGENTS, humans, llm, "greedy-dfs", pm=pm)
        factory = pm.registry("human_model").get(humans)
        source = start or getattr(factory, "population_file", None)
        if source is None:
            raise PopulationError(f"human model {humans!r} has no population file; "
                                  "give one with --start")
        spec = load_population(source)
        chosen = cal.parse_knobs(knobs, spec) if knobs else list(cal.DEFAULT_KNOBS)
    except (HrtmlError, ValueError) as error:
        raise fail(error) from None
    n_workers = workers or (1 if one_model_per_worker(llm, pm) else default_workers())
    began = time.perf_counter()

    def evaluate(candidate, on_seed=seed, n=participants):
        still: cal.Scores = {}
        scores = cal.simulate(candidate, pm=pm, seed=on_seed, participants=n, llm=llm,
                              layouts=targets.layouts, seconds=seconds, workers=n_workers,
                              still=still)
        return cal.figures(scores, targets, still)

    def progress(used: int, value: float, best: float) -> None:
        if not quiet:
            typer.echo(f"  evaluation {used}/{budget}: loss {value:.4f} (best {best:.4f}), "
                       f"{time.perf_counter() - began:.0f} s", err=True)

    result = cal.fit(spec, chosen, evaluate, targets, budget, progress=progress)
    validated = evaluate(result.spec, validate_seed, validate_participants)
    rows = cal.table(targets, result.figures, validated)
    record = {
        "targets": "hrtml_core/evaluation/hrtml_study.toml", "llm": llm,
        "seed": seed, "participants": participants, "validate_seed": validate_seed,
        "validate_participants": validate_participants, "budget": budget,
        "evaluations": len(result.history), "loss": result.loss,
        "validation_loss": cal.loss(validated, targets),
        "knobs": [k.name for k in chosen],
        "table": [dict(zip(("figure", "target", "fit", "validation"), r, strict=True))
                  for r in rows],
        "by_mode_fit": {f"{lay}/{m}": round(v, 2) for (lay, m), v in
                        result.figures.by_mode.items()},
        "by_mode_validation": {f"{lay}/{m}": round(v, 2) for (lay, m), v in
                               validated.by_mode.items()},
    }
    fitted = result.spec.model_copy(update={
        "description": f"Fitted by hrtml calibrate to HRT-ML's figures under --llm {llm}.",
        "fit": record})
    save_population(fitted, out)
    _print(rows, seed, validate_seed)
    if not quiet:
        typer.echo(f"fitted population -> {out} ({len(result.history)} evaluations, "
                   f"{time.perf_counter() - began:.0f} s)", err=True)


def _print(rows: list[tuple[str, str, str, str]], seed: int, other: int) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="HRT-ML's figures against the simulation", title_justify="left")
    for name in ("figure", "target", f"fit (seed {seed})", f"validation (seed {other})"):
        table.add_column(name, justify="left" if name == "figure" else "right")
    for row in rows:
        table.add_row(*row)
    Console().print(table)
