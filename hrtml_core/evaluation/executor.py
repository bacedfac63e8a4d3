"""What runs an evaluation's trials: the `executor` plugin kind and what it is handed.

`run_eval` decides which trials are missing from the store and what happened to them;
an executor only plays the trials it is given and yields one `TrialResult` each, as they
finish. The built-ins (`hrtml_plugins.executors`) are ``local`` (worker processes on this
machine, each writing into the store) and ``ray`` (one Ray task per trial; the driver
alone writes). Another engine is one more ``register_executors`` plugin.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from pydantic import BaseModel, ConfigDict, Field

from hrtml_core.evaluation.plan import EvalError, TrialSpec
from hrtml_core.evaluation.results import TrialResult
from hrtml_core.plugins import HrtmlPluginManager, PluginError
from hrtml_core.store.texts import CallStorage

DEFAULT_EXECUTOR = "local"


class ExecutorOptions(BaseModel):
    """The options `hrtml eval` passes to an executor's factory (None: its default)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    workers: int | None = Field(default=None, ge=1)
    """Trials played at once (local: worker processes; ray: CPUs of a local instance)."""
    address: str | None = None
    """A cluster to join (ray); None starts one on this machine."""
    max_concurrent_llm: int | None = Field(default=None, ge=1)
    """Hosted-model calls in flight at once across every worker (ray)."""
    context: str | None = None
    """The multiprocessing start method (local)."""


@dataclass(frozen=True)
class EvalJob:
    """What every trial of one `run_eval` shares: the store, the plugins, how calls are kept."""

    db: str
    pm: HrtmlPluginManager
    store_calls: CallStorage = "compact"


@runtime_checkable
class TrialExecutor(Protocol):
    """Plays trials and yields a `TrialResult` per trial as each finishes (any order).

    Results for trials another run holds are `claimed`; a trial that could not be played
    has `error` set (the sweep goes on). `workers` is how many trials run at once, for
    the summary line.
    """

    name: str
    workers: int

    def run(self, pending: Sequence[TrialSpec], job: EvalJob) -> Iterator[TrialResult]: ...

    def close(self) -> None: ...


def build_executor(name: str, options: ExecutorOptions, pm: HrtmlPluginManager
                   ) -> TrialExecutor:
    """The executor registered as `name`, built with `options` (an unknown name lists the
    known ones; an executor that cannot run here says why, before any trial)."""
    try:
        factory = pm.registry("executor").get(name)
    except PluginError as error:
        raise EvalError(f"--executor: {error}") from None
    return factory(options)


def refuse_options(name: str, options: ExecutorOptions, *taken: str) -> None:
    """An option the executor `name` does not take is an error naming it."""
    flags = {"workers": "--workers", "address": "--address",
             "max_concurrent_llm": "--max-concurrent-llm", "context": "context"}
    for field, flag in flags.items():
        if field not in taken and getattr(options, field) is not None:
            raise EvalError(f"{flag} is not an option of the {name} executor "
                            f"(it takes {', '.join(flags[t] for t in taken) or 'none'})")
