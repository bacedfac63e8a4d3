"""Helpers for the web tests: start `hrtml play|study|replay` on a free port, drive chromium.

Browser tests skip (with the reason) only when playwright or /usr/bin/chromium is missing.
Screenshots go to tests/screenshots/ (gitignored), one folder per test.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCREENSHOTS = ROOT / "tests" / "screenshots"
CHROMIUM = os.environ.get("HRTML_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-quic"]


def need_browser() -> None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.skip("playwright is not installed (pip install 'hrtml[dev]')")
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        pytest.skip(f"chromium not found at {CHROMIUM} (apt-get install chromium)")


def shots(name: str) -> Path:
    folder = SCREENSHOTS / name
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


class Server:
    """`hrtml ARGS --no-browser --port 0` as a subprocess; `url` is the printed address."""

    def __init__(self, *args: str, cwd: Path) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "hrtml_core.cli", *args, "--no-browser", "--port", "0"],
            cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            found = re.search(r"(http://\S+)", line)
            if found:
                self.url = found.group(1)
                self.port = int(re.search(r":(\d+)/", self.url).group(1))
                return
        self.stop()
        raise RuntimeError("server did not start:\n" + "".join(self.lines))

    @property
    def ws_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}/ws"

    @property
    def origin(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        rest = self.proc.stdout.read() if self.proc.stdout else ""
        return "".join(self.lines) + (rest or "")


@contextlib.contextmanager
def server(*args: str, cwd: Path) -> Iterator[Server]:
    s = Server(*args, cwd=cwd)
    try:
        yield s
    finally:
        s.stop()


@contextlib.contextmanager
def browser() -> Iterator:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def wait_for(page, expression: str, timeout: float = 15.0):
    """Poll a JS expression in the page until truthy; its value."""
    page.wait_for_function(expression, timeout=timeout * 1000)
    return page.evaluate(expression)


def ws_connect(srv: Server, origin: str | None = None):
    from websockets.sync.client import connect

    return connect(srv.ws_url, origin=origin or srv.origin, open_timeout=10,
                   max_size=None)


def recv_until(ws, kind: str, timeout: float = 20.0) -> list[dict]:
    """Messages until one of `kind` arrives (included), within `timeout` seconds."""
    got, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        got.append(json.loads(ws.recv(timeout=max(0.1, deadline - time.monotonic()))))
        if got[-1]["type"] == kind:
            return got
    raise TimeoutError(f"no {kind!r} message within {timeout} s")
