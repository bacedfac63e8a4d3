"""`hrtml eval` and `hrtml report`: the study design played headless, and its plots.

Both import their machinery inside the command body so `hrtml --help` stays
fast. User errors (an unknown mode, a file that is not a store) print one
line on stderr and exit 2, whether run through `main()` or a test runner.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from hrtml_core.cli.common import (
    MAX_PARTICIPANTS,
    MAX_WORKERS,
    bad_trial_options,
    fail,
    one_model_per_worker,
    plugin_manager,
    too_short,
)


def _bad_option(participants: int, seconds: float | None, workers: int | None, llm: str,
                layouts: str | None) -> str | None:
    """What is wrong with the options, in one line (None: nothing), before any work starts."""
    if layouts is not None and not _names(layouts, ()):
        return "--layouts is empty: give at least one layout"
    return bad_trial_options(participants, seconds, workers, llm)


def _bad_executor(executor: str, address: str | None, max_llm: int | None,
                  store_calls: str) -> str | None:
    """What is wrong with the executor and storage options, in one line (None: nothing)."""
    from hrtml_core.store.texts import CALL_STORAGE

    if not executor.strip():
        return "--executor is empty: give one (local, ray)"
    if address is not None and not address.strip():
        return "--address is empty: give the Ray cluster's address (or leave it out)"
    if max_llm is not None and max_llm < 1:
        return f"--max-concurrent-llm must be at least 1, not {max_llm}"
    if store_calls not in CALL_STORAGE:
        return f"--store-calls is {' or '.join(CALL_STORAGE)}, not {store_calls!r}"
    return None


def _names(text: str | None, default: tuple[str, ...]) -> list[str]:
    if text is None:
        return list(default)
    return list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))


def eval_command(
    ctx: typer.Context,
    layouts: Annotated[str | None, typer.Option(
        "--layouts", help="Comma-separated layouts. (default: easy,medium,hard)")] = None,
    modes: Annotated[str | None, typer.Option(
        "--modes", help="Comma-separated feedback modes. "
        "(default: inactive,passive,active,superactive,adaptive; unregistered ones "
        "skipped)")] = None,
    humans: Annotated[str, typer.Option(
        "--humans", help="sim: a sampled population; or one human model for everyone "
        "(greedy, follower) with per-participant seeds.")] = "sim",
    participants: Annotated[int, typer.Option(
        "--participants", help=f"Simulated participants (1 to {MAX_PARTICIPANTS}).")] = 16,
    population: Annotated[Path | None, typer.Option(
        "--population", help="A population file (JSON, e.g. from hrtml calibrate): its "
        "model plays every participant. (default: the model's fitted population)")] = None,
    seconds: Annotated[float | None, typer.Option(
        "--seconds", help="Trial length in seconds. (default: each layout's own)")] = None,
    llm: Annotated[str, typer.Option("--llm", help="Reasoning backend.")] = "rules",
    planner: Annotated[str, typer.Option("--planner", help="Path planner.")] = "greedy-dfs",
    seed: Annotated[int, typer.Option(
        "--seed", help="Seeds the population, the trial orders and the trials.")] = 0,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Worker processes; 1 runs in this process. (default: the "
        f"number of CPUs, but 1 for --llm local and local+rules, whose every worker runs "
        f"its own llama.cpp; at most {MAX_WORKERS})")] = None,
    db: Annotated[Path, typer.Option(
        "--db", help="The SQLite store; rerun with the same one to resume.")]
    = Path("hrtml-eval.db"),
    executor: Annotated[str, typer.Option(
        "--executor", help="What plays the trials: local (worker processes here) or ray "
        "(a Ray cluster; pip install 'hrtml[ray]').")] = "local",
    address: Annotated[str | None, typer.Option(
        "--address", help="The Ray cluster to join (auto, HOST:PORT, ray://HOST:10001). "
        "(default: start one on this machine)")] = None,
    max_concurrent_llm: Annotated[int | None, typer.Option(
        "--max-concurrent-llm", help="Hosted-model calls in flight at once across the "
        "whole cluster (ray).")] = None,
    store_calls: Annotated[str, typer.Option(
        "--store-calls", help="How backend calls are stored: compact (rules answers by "
        "reference, model texts compressed) or full (every request and response inline, "
        "for debugging).")] = "compact",
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print the summary as a JSON list of rows instead of tables.")] = False,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress bar and no status line.")] = False,
) -> None:
    """Play HRT-ML's design headless: layouts x feedback modes x simulated participants.

    Each participant plays every (layout, mode) scenario once, in its own
    seeded random order, as in the paper. Trials run in parallel and go into
    the store; rerunning with the same store and settings skips finished
    trials. The results are simulations, not a study with people.
    """
    from hrtml_core import evaluation as ev
    from hrtml_core.errors import HrtmlError
    from hrtml_core.store.queries import simulated_names
    from hrtml_core.text import printable

    problem = _bad_option(participants, seconds, workers, llm, layouts) or _bad_executor(
        executor, address, max_concurrent_llm, store_calls)
    if problem:
        raise fail(problem)
    try:
        pm = plugin_manager(ctx)
        layout_names = _names(layouts, ev.DEFAULT_LAYOUTS)
        mode_names, skipped = ev.check_names(layout_names, _names(modes, ev.DEFAULT_MODES),
                                             humans, llm, planner, pm=pm,
                                             skip_missing_modes=modes is None)
        short = too_short(seconds, layout_names)
        if short:
            raise fail(short)
        for mode in skipped:
            typer.echo(f"warning: feedback mode {mode!r} is not registered: skipped", err=True)
        if llm == "auto":  # resolved once, so the stored settings name the real backend
            from hrtml_core.reasoning.select import choose

            choice = choose(llm, pm)
            typer.echo(f"backend: {choice.describe()}", err=True)
            llm = choice.name if choice.arg is None else f"{choice.name}:{choice.arg}"
        read_only = _read_only(db)
        if read_only:
            raise fail(read_only)
        _check_backend(llm, pm)
        if workers is None and one_model_per_worker(llm, pm):
            workers = 1
            typer.echo(f"workers: 1 (--llm {printable(llm)} runs its own model in each "
                       "worker; give --workers to run more)", err=True)
        runner = ev.build_executor(executor.strip(), ev.ExecutorOptions(
            workers=workers, address=address, max_concurrent_llm=max_concurrent_llm), pm)
        people = ev.participants(participants, humans, seed, pm=pm, population=population)
        plan = ev.plan_trials(layout_names, mode_names, people, seed=seed, seconds=seconds,
                              backend=llm, planner=planner)
        with _progress(quiet) as progress:
            run = ev.run_eval(plan, db, pm=pm, progress=progress, executor=runner,
                              store_calls=store_calls)  # type: ignore[arg-type]
        metrics = ev.trial_metrics(db, run.trial_ids, simulated=simulated_names(pm))
    except HrtmlError as error:
        raise fail(error) from None
    rows = ev.summarize(metrics)
    paired = ev.paired_comparison(metrics)
    if as_json:
        typer.echo(json.dumps(rows, indent=2))
    else:
        _print_tables(rows, people[0].model if population is not None else humans)
        _print_paired(paired, llm)
    if not quiet:
        rate = run.ran / run.seconds if run.seconds > 0 else 0.0
        typer.echo(f"{len(plan)} trials: {run.ran} run, {run.skipped} already in the store, "
                   f"{len(run.failed)} failed; {run.seconds:.1f} s ({rate:.1f} trials/s, "
                   f"{run.workers} workers, {run.executor}) -> {db}", err=True)
    for spec, error in run.failed[:5]:
        typer.echo(f"error: trial {spec.layout}/{spec.mode}/{spec.participant} failed: {error}",
                   err=True)
    if run.failed:
        raise typer.Exit(1)


def _read_only(db: Path) -> str | None:
    """Why the store cannot be written (None: it can), said once before any trial: the
    file, or the folder its journal files (and a new store) go in, is not writable."""
    import os

    if str(db) == ":memory:":
        return None
    folder = db.parent if str(db.parent) else Path(".")
    try:
        if db.exists() and not db.is_file():
            return f"--db {db}: not a file"
        if db.exists() and not os.access(db, os.W_OK):
            return f"--db {db}: the store is read-only (no write permission on the file)"
        if folder.is_dir() and not os.access(folder, os.W_OK | os.X_OK):
            return (f"--db {db}: cannot write in the folder {folder} (the store and its "
                    "journal files need it); choose another --db")
    except OSError as error:  # a folder on the way that may not be entered
        return f"--db {db}: cannot reach it ({error.strerror or error})"
    return None


def _check_backend(llm: str, pm: Any) -> None:
    """Build the backend once and check it (key, extra, model file) before any trial, as
    ``hrtml chat`` does, so a backend that cannot run is one error, not a failed trial
    each. Workers build their own."""
    from hrtml_core.reasoning.select import resolve_backend

    backend = resolve_backend(llm, pm)
    try:
        backend.check_ready()
    finally:
        backend.close()


class _progress:
    """A rich progress bar on stderr, refreshed by the callback (no thread: workers fork)."""

    def __init__(self, quiet: bool) -> None:
        self.enabled = not quiet and sys.stderr.isatty()
        self.bar: Any = None
        self.task: Any = None

    def __enter__(self) -> Any:
        if not self.enabled:
            return None
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.bar = Progress(TextColumn("trials"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), TimeRemainingColumn(),
                            console=Console(stderr=True), auto_refresh=False, transient=True)
        self.bar.start()
        self.task = self.bar.add_task("trials", total=None)
        return self.update

    def update(self, done: int, total: int) -> None:
        self.bar.update(self.task, completed=done, total=total, refresh=True)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()


def _share_text(row: dict[str, Any]) -> str:
    """Where an adaptive mode spent its ticks, e.g. "passive 40%, active 60%"."""
    share = row["mode_share"]
    if list(share) == [row["mode"]]:
        return ""
    return ", ".join(f"{k} {v:.0%}" for k, v in share.items())


def _shown(text: object) -> str:
    """A name from a file or an option, fit for a rich table: no terminal escapes or
    control characters (`printable`), and no rich markup (``[red]`` is printed as is)."""
    from rich.markup import escape

    from hrtml_core.text import printable

    return escape(printable(text))


def _print_tables(rows: list[dict[str, Any]], humans: str) -> None:
    """One table per layout, one row per mode (and human model, if several).

    Where an adaptive mode spent its time goes on a line under the table, so
    the table fits an 80-column terminal.
    """
    from rich.console import Console
    from rich.table import Table

    from hrtml_core.report import fmt

    console = Console()
    several = len({r["human"] for r in rows}) > 1
    for layout in dict.fromkeys(r["layout"] for r in rows):
        table = Table(title=f"{_shown(layout)}: simulated humans ({_shown(humans)}), "
                      "means per trial", title_justify="left")
        columns = ["mode"] + (["human"] if several else []) + [
            "n", "score", "sd", "soups", "msgs", "reading", "fallbacks"]
        for name in columns:
            table.add_column(name, justify="left" if name in ("mode", "human") else "right",
                             no_wrap=True)
        mine = [r for r in rows if r["layout"] == layout]
        for r in mine:
            table.add_row(_shown(r["mode"]), *([_shown(r["human"])] if several else []),
                          str(r["trials"]),
                          fmt(r["score_mean"]), fmt(r["score_sd"]), fmt(r["soups_mean"], 2),
                          fmt(r["robot_messages_mean"]), fmt(r["reading_ticks_mean"]),
                          fmt(r["fallbacks_mean"], 2))
        console.print(table)
        for r in mine:
            if _share_text(r):
                who = f" ({r['human']})" if several else ""
                console.print(_shown(f"  {r['mode']}{who} spent its ticks in: "
                                     f"{_share_text(r)}"))
    console.print("[dim]msgs: robot messages; reading: ticks the simulated human lost reading "
                  "them; fallbacks: backend answers replaced by the rules backend.[/dim]")


def _print_paired(rows: list[dict[str, Any]], llm: str) -> None:
    """Adaptive against the best fixed mode, per layout: the paired difference and its CI."""
    if not rows:
        return
    from rich.console import Console
    from rich.table import Table

    from hrtml_core.report import fmt

    several = len({r["human"] for r in rows}) > 1
    table = Table(title=_shown(f"adaptive - best fixed mode, paired by participant "
                               f"(--llm {llm})"), title_justify="left")
    for name in ["layout"] + (["human"] if several else []) + [
            "best fixed", "n", "adaptive", "best", "diff", "95% CI"]:
        table.add_column(name, justify="left" if name in ("layout", "human", "best fixed")
                         else "right", no_wrap=True)
    for r in rows:
        ci = "" if r["ci_low"] is None else f"[{fmt(r['ci_low'])}, {fmt(r['ci_high'])}]"
        table.add_row(_shown(r["layout"]), *([_shown(r["human"])] if several else []),
                      _shown(r["best_fixed"]),
                      str(r["pairs"]), fmt(r["mode_mean"]), fmt(r["best_mean"]),
                      fmt(r["diff_mean"]), ci)
    Console().print(table)


def report_command(
    ctx: typer.Context,
    db: Annotated[Path, typer.Argument(help="An hrtml store (from eval, play or a study).")],
    out: Annotated[str | None, typer.Option(
        "--out", "-o", help="Output folder. (default: <db name>-report next to the db)")]
    = None,
) -> None:
    r"""Write plots (PNG), trials.csv and README.txt from a store's finished trials.

    Score box plots per layout by feedback mode (the paper's figure), robot
    messages and reading time by mode, and the adaptive mode's timeline.
    Needs matplotlib: pip install 'hrtml\[report]'.
    """
    from hrtml_core.errors import HrtmlError
    from hrtml_core.report import write_report
    from hrtml_core.store.queries import simulated_names

    if out is not None and not out.strip():
        raise fail("--out is empty: give a folder for the report")
    try:
        report = write_report(db, out, simulated=simulated_names(plugin_manager(ctx)))
    except HrtmlError as error:
        raise fail(error) from None
    typer.echo(f"report of {report.trials} trials ({report.source}) in {report.out}/")
    for file in report.files:
        typer.echo(f"  {file}")
    for note in report.notes:
        typer.echo(f"note: {note}")
