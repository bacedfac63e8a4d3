"""The ``local`` executor: trials in worker processes on this machine, each writing the store.

What `hrtml eval` has always done: a `multiprocessing` pool (fork where there is one), each
worker with its own store connection and plugin manager, playing one trial at a time and
writing its ticks as it goes (`EvalSink`); one worker (or one trial) runs in this process.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator, Sequence

from hrtml_core.evaluation.executor import EvalJob, ExecutorOptions, refuse_options
from hrtml_core.evaluation.plan import TrialSpec
from hrtml_core.evaluation.results import TrialResult
from hrtml_core.evaluation.run import (
    MP_CONTEXT,
    _init_worker,
    _run_in_worker,
    default_workers,
    open_store,
    run_trial,
)


class LocalExecutor:
    """A pool of `workers` processes (default: one per CPU), or this process for one."""

    name = "local"

    def __init__(self, options: ExecutorOptions | None = None) -> None:
        options = options or ExecutorOptions()
        refuse_options(self.name, options, "workers", "context")
        self.workers = options.workers or default_workers()
        self.context = options.context or MP_CONTEXT

    def run(self, pending: Sequence[TrialSpec], job: EvalJob) -> Iterator[TrialResult]:
        if self.workers == 1 or len(pending) == 1:
            with open_store(job) as store:
                for spec in pending:
                    yield run_trial(spec, store, job.pm)
            return
        ctx = multiprocessing.get_context(self.context)
        with ctx.Pool(min(self.workers, len(pending)), initializer=_init_worker,
                      initargs=(job.db, job.pm.entry_points_loaded, os.getpid(),
                                job.store_calls)) as pool:
            yield from pool.imap_unordered(_run_in_worker, pending, chunksize=1)
            pool.close()
            pool.join()

    def close(self) -> None:
        """Nothing outlives `run` (the pool is joined there)."""
