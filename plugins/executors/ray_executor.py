"""The ``ray`` executor: one Ray task per trial; the driver alone writes the store.

Workers never open the SQLite file (it may be on another machine, and SQLite over a network
filesystem is not safe): each task plays its trial into memory (`play_in_memory`) and
returns the rows, which the driver writes as results arrive (`ray.wait`), so the progress
bar moves as trials finish. Before a task is sent, the driver claims the trial's settings
in the store, so resuming and two runs on one store behave as with the local executor.

- Without an address a Ray instance is started on this machine (`num_cpus` = `--workers`,
  default the CPUs here; no dashboard); with one (``auto``, ``ray://host:10001``,
  ``host:6379``) the cluster is joined.
- Worker processes are reused across tasks, each with its plugin manager built once; a
  local model (llama.cpp) is loaded once per worker process and kept (the local backend
  caches it per process).
- `max_concurrent_llm`: calls to hosted models (the ``litellm`` backend) go through one
  `LLMSlots` actor, a semaphore for the whole cluster, so a sweep keeps under a rate limit.
- A task that raises or whose worker dies is sent again, up to `retries` more times; then
  its trial is closed as crashed with the error kept (`write_failed`) and the sweep goes on.
"""

from __future__ import annotations

import asyncio
import socket
import time
from collections import deque
from collections.abc import Iterator, Sequence
from typing import Any

import ray

from hrtml_core.errors import HrtmlError
from hrtml_core.evaluation.executor import EvalJob, ExecutorOptions, refuse_options
from hrtml_core.evaluation.plan import TrialSpec
from hrtml_core.evaluation.results import TrialClaimed, TrialResult
from hrtml_core.evaluation.run import default_workers, open_store
from hrtml_core.evaluation.shipped import (
    PlayedTrial,
    claim_ahead,
    play_in_memory,
    write_failed,
    write_played,
)
from hrtml_core.plugins import HrtmlPluginManager

RETRIES = 2
"""Times a failed task is sent again before its trial is recorded failed."""
IN_FLIGHT_PER_CPU = 2
"""Tasks sent ahead per cluster CPU (claims are taken just before sending)."""
HOSTED_BACKENDS = frozenset({"litellm"})
"""Registered backends whose calls `max_concurrent_llm` limits."""
CONNECT_SECONDS = 5.0
"""How long `check_address` waits for the cluster's port to answer."""


@ray.remote(num_cpus=0)
class LLMSlots:
    """A semaphore for the whole cluster: at most `limit` hosted-model calls at once."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.busy = 0
        self.peak = 0
        self._free: asyncio.Semaphore | None = None

    async def acquire(self) -> None:
        if self._free is None:  # made on the actor's event loop
            self._free = asyncio.Semaphore(self.limit)
        await self._free.acquire()
        self.busy += 1
        self.peak = max(self.peak, self.busy)

    async def release(self) -> None:
        assert self._free is not None
        self.busy -= 1
        self._free.release()

    async def figures(self) -> dict[str, int]:
        """The limit, calls in flight now and the most there were at once."""
        return {"limit": self.limit, "busy": self.busy, "peak": self.peak}


class SlotLimited:
    """A backend whose `complete` waits for a slot of `LLMSlots`; the rest is the backend's."""

    def __init__(self, backend: Any, slots: Any) -> None:
        self._backend = backend
        self._slots = slots

    def __getattr__(self, name: str) -> Any:
        return getattr(self._backend, name)

    def complete(self, request: Any) -> Any:
        ray.get(self._slots.acquire.remote())
        try:
            return self._backend.complete(request)
        finally:
            self._slots.release.remote()


_pm: HrtmlPluginManager | None = None
"""A worker process's plugin manager, built by its first task and kept."""


def _worker_pm(load_entry_points: bool) -> HrtmlPluginManager:
    global _pm
    if _pm is None:
        from hrtml_core.plugins import get_plugin_manager

        _pm = get_plugin_manager(load_entry_points=load_entry_points)
    return _pm


def play_task(spec: TrialSpec, load_entry_points: bool, slots: Any = None) -> PlayedTrial:
    """The body of a trial's task on a worker (raises on failure: the driver retries)."""
    pm = _worker_pm(load_entry_points)
    backend = None
    if slots is not None and spec.backend != "rules":
        from hrtml_core.reasoning.select import choose, resolve_backend

        if choose(spec.backend, pm).name in HOSTED_BACKENDS:
            backend = SlotLimited(resolve_backend(spec.backend, pm), slots)
    return play_in_memory(spec, pm, backend=backend)


class RayExecutor:
    """Trials as Ray tasks; `task` is what each runs (`play_task`; tests swap it)."""

    name = "ray"

    def __init__(self, options: ExecutorOptions | None = None, *, retries: int = RETRIES,
                 task: Any = None) -> None:
        options = options or ExecutorOptions()
        refuse_options(self.name, options, "workers", "address", "max_concurrent_llm")
        self.address = options.address
        self.max_concurrent_llm = options.max_concurrent_llm
        self.retries = retries
        self.workers = options.workers or (default_workers() if self.address is None else 0)
        self._task = task or play_task
        self._started = False
        self.slots: Any = None
        if self.address is not None:
            check_address(self.address)  # Ray would retry an unreachable one for ever

    def _connect(self) -> None:
        if ray.is_initialized():  # a caller (a notebook, a test) connected already
            pass
        elif self.address is None:
            ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False,
                     configure_logging=False)
            self._started = True
        else:
            try:
                ray.init(address=self.address, log_to_driver=False, configure_logging=False)
            except (ConnectionError, RuntimeError, ValueError) as error:
                raise HrtmlError(f"--address {self.address}: cannot join the Ray cluster: "
                                 f"{error}") from None
            self._started = True
        self.workers = int(ray.cluster_resources().get("CPU", 1))

    def run(self, pending: Sequence[TrialSpec], job: EvalJob) -> Iterator[TrialResult]:
        self._connect()
        if self.max_concurrent_llm is not None:
            self.slots = LLMSlots.remote(self.max_concurrent_llm)
        remote = ray.remote(max_retries=0)(self._task)  # retries are ours, and counted
        load = job.pm.entry_points_loaded
        queue = deque(pending)
        flying: dict[Any, tuple[TrialSpec, int, int, float]] = {}
        cap = max(1, self.workers * IN_FLIGHT_PER_CPU)

        def send(spec: TrialSpec, trial_id: int, attempt: int, started: float) -> None:
            ref = remote.options(num_cpus=1).remote(spec, load, self.slots)
            flying[ref] = (spec, trial_id, attempt, started)

        with open_store(job) as store:
            while queue or flying:
                while queue and len(flying) < cap:
                    spec = queue.popleft()
                    try:
                        trial_id = claim_ahead(store, spec)
                    except TrialClaimed as held:
                        yield TrialResult(key=spec.key, trial_id=held.trial_id, claimed=True)
                        continue
                    send(spec, trial_id, 1, time.perf_counter())
                (ref,), _ = ray.wait(list(flying), num_returns=1)
                spec, trial_id, attempt, started = flying.pop(ref)
                try:
                    played: PlayedTrial = ray.get(ref)
                except Exception as error:  # noqa: BLE001 - a task raised or its worker died
                    if attempt <= self.retries:
                        send(spec, trial_id, attempt + 1, started)
                        continue
                    message = _describe(error)
                    write_failed(store, trial_id, message)
                    yield TrialResult(key=spec.key, trial_id=None, error=message,
                                      attempts=attempt,
                                      wall_seconds=time.perf_counter() - started)
                    continue
                write_played(store, trial_id, spec, played)
                yield TrialResult(key=spec.key, trial_id=trial_id, score=played.score,
                                  soups=played.soups, attempts=attempt,
                                  wall_seconds=time.perf_counter() - started)

    def close(self) -> None:
        """Stop the Ray instance this executor started (a joined cluster stays up)."""
        if self._started and ray.is_initialized():
            ray.shutdown()
        self._started = False


def check_address(address: str, timeout: float = CONNECT_SECONDS) -> None:
    """Refuse, in one line, an address that is malformed or where nothing listens
    (``auto`` is left to Ray, which says at once when no cluster runs here)."""
    if address == "auto":
        return
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    if not colon or not port.isdigit() or not host or not 0 < int(port) < 65536:
        raise HrtmlError(f"--address {address!r}: give auto, HOST:PORT (the head's GCS, "
                         "6379 by default) or ray://HOST:PORT (Ray Client, 10001)")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as error:
        raise HrtmlError(f"--address {address}: no Ray cluster answers there "
                         f"({error.strerror or error})") from None


def _describe(error: BaseException) -> str:
    """The task's own error, in one line, without Ray's traceback wrapping."""
    cause = getattr(error, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {cause}".splitlines()[0]
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[-1] if text else ''}"[:500]


__all__ = [
    "CONNECT_SECONDS",
    "HOSTED_BACKENDS",
    "RETRIES",
    "LLMSlots",
    "RayExecutor",
    "SlotLimited",
    "check_address",
    "play_task",
]
