"""A tiny OpenAI-compatible chat server for tests: scripted replies over real HTTP.

It listens on 127.0.0.1 (port 0: the system picks a free one), answers
`POST /v1/chat/completions` with the next scripted `Reply`, and keeps every
request it received (parsed JSON body and headers) so a test can assert on
what the client sent. Nothing of the client is mocked: the bytes go through
the loopback interface.

    with StubServer([Reply.chat('{"query_type": 1}'), Reply.error(429)]) as server:
        backend = LitellmBackend("openai/stub", base_url=server.url)
        ...
        assert len(server.requests) == 2

A script entry is a `Reply` or a function of the request body returning one.
When the script runs out the server answers `default` (an HTTP 500 unless
given), so a test that makes more calls than it expected fails loudly rather
than hanging. Delayed replies wait on an event that `stop()` sets, so the
server always stops at once.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Self


@dataclass
class Reply:
    """One scripted HTTP answer."""

    status: int = 200
    body: dict[str, Any] = field(default_factory=dict)
    headers: dict[str, str] = field(default_factory=dict)
    delay: float = 0.0
    """Seconds to wait before answering (cut short when the server stops)."""

    @classmethod
    def chat(cls, content: str, prompt_tokens: int = 11, completion_tokens: int = 7,
             delay: float = 0.0) -> Reply:
        """A successful chat completion whose message content is `content`."""
        return cls(200, {
            "id": "chatcmpl-stub",
            "object": "chat.completion",
            "created": int(time.time()),
            "model": "stub",
            "choices": [{"index": 0, "finish_reason": "stop",
                         "message": {"role": "assistant", "content": content}}],
            "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                      "total_tokens": prompt_tokens + completion_tokens},
        }, delay=delay)

    @classmethod
    def error(cls, status: int, message: str = "", headers: dict[str, str] | None = None,
              kind: str | None = None) -> Reply:
        """An OpenAI-style error body with this HTTP status."""
        kind = kind or {400: "invalid_request_error", 401: "authentication_error",
                        429: "rate_limit_exceeded"}.get(status, "server_error")
        return cls(status, {"error": {"message": message or f"stub error {status}",
                                      "type": kind, "param": None, "code": None}},
                   headers=dict(headers or {}))


Script = Reply | Callable[[dict[str, Any]], Reply]


@dataclass
class Received:
    """A request the server got."""

    path: str
    headers: dict[str, str]
    body: dict[str, Any]
    at: float

    @property
    def messages(self) -> list[dict[str, Any]]:
        return list(self.body.get("messages", []))

    @property
    def text(self) -> str:
        """Every message content joined, for `in` assertions."""
        return "\n".join(str(m.get("content", "")) for m in self.messages)


class StubServer:
    """Start with `start()` or `with`; `url` is the base URL to give a client (ends in /v1)."""

    def __init__(self, script: list[Script] | None = None, default: Reply | None = None) -> None:
        self.script: list[Script] = list(script or [])
        self.default = default or Reply.error(500, "the stub server has no reply left")
        self.requests: list[Received] = []
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._httpd: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None

    # -- life cycle
    @property
    def url(self) -> str:
        assert self._httpd is not None, "start the server first"
        host, port = self._httpd.server_address[:2]
        return f"http://{host}:{port}/v1"

    def start(self) -> StubServer:
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:  # keep test output quiet
                pass

            def do_GET(self) -> None:
                if self.path.rstrip("/").endswith("/models"):
                    self._send(Reply(200, {"object": "list", "data": [
                        {"id": "stub", "object": "model", "owned_by": "stub"}]}))
                else:
                    self._send(Reply.error(404, f"no route {self.path}"))

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                raw = self.rfile.read(length) if length else b""
                try:
                    body = json.loads(raw or b"{}")
                except ValueError:
                    body = {"_raw": raw.decode("utf-8", "replace")}
                if not self.path.rstrip("/").endswith("/chat/completions"):
                    self._send(Reply.error(404, f"no route {self.path}"))
                    return
                reply = server._next(Received(self.path, dict(self.headers), body,
                                              time.perf_counter()))
                if reply.delay and server._stopping.wait(reply.delay):
                    self.close_connection = True  # stopping: hang up, the client sees an error
                    return
                self._send(reply)

            def _send(self, reply: Reply) -> None:
                data = json.dumps(reply.body).encode()
                try:
                    self.send_response(reply.status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    for name, value in reply.headers.items():
                        self.send_header(name, value)
                    self.end_headers()
                    self.wfile.write(data)
                except OSError:  # the client gave up (a timeout test): nothing to do
                    pass

        self._httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self._httpd.daemon_threads = True
        self._thread = threading.Thread(target=self._httpd.serve_forever,
                                        kwargs={"poll_interval": 0.05},
                                        name="openai-stub", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopping.set()
        if self._httpd is not None:
            self._httpd.shutdown()
            self._httpd.server_close()
            self._httpd = None
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- replies
    def _next(self, received: Received) -> Reply:
        with self._lock:
            self.requests.append(received)
            entry = self.script.pop(0) if self.script else self.default
        return entry(received.body) if callable(entry) else entry

    def add(self, *replies: Script) -> None:
        with self._lock:
            self.script.extend(replies)
