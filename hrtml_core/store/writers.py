"""Which process wrote a running trial, and whether it may still be writing.

A trial row keeps its writer as `host:pid:token`; `Store.mark_crashed_trials`,
`claim_trial` and `mark_abandoned` ask `writer_alive` before they take a
running trial over.
"""

from __future__ import annotations

import os
import socket
import uuid
from pathlib import Path

_PROCESS_TOKEN = uuid.uuid4().hex[:12]
"""Tells this process from an earlier one that had the same pid (containers reuse pids)."""


def writer_id() -> str:
    """This process, as trial rows name their writer."""
    return f"{socket.gethostname()}:{os.getpid()}:{_PROCESS_TOKEN}"


def writer_alive(writer: str | None) -> bool:
    """Whether the process that started a trial may still be writing to it."""
    if not writer:
        return False
    try:
        host, pid_text, token = writer.rsplit(":", 2)
        pid = int(pid_text)
    except ValueError:
        return False
    if host != socket.gethostname():
        return False  # WAL needs shared memory: a writer on another host cannot use this file
    if pid == os.getpid():
        return token == _PROCESS_TOKEN
    if os.name == "nt":
        return True  # no cheap liveness probe (os.kill would terminate it): keep it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return not _dying(pid)


def _dying(pid: int) -> bool:
    """A killed process not yet reaped (a zombie) still answers `kill(pid, 0)`: it is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False  # no /proc (not Linux), or it just went: kill(pid, 0) had the say
    return stat[stat.rfind(")") + 2:][:1] in ("Z", "X")
