"""The local web server: one page, one WebSocket per tab, one isolated worker per tab.

FastAPI and uvicorn are imported here only (the `web` extra). The server binds
127.0.0.1 unless told otherwise; on any other address it requires a per-run
token in the URL. Every WebSocket checks its Origin (same origin as the page)
and every incoming message its size, rate and schema (`messages`).
"""

# No `from __future__ import annotations`: FastAPI reads the endpoints' annotations, which
# name classes imported inside create_app.

import asyncio
import ipaddress
import secrets
import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from typing import Any
from urllib.parse import urlsplit

from hrtml_core.web import require_web
from hrtml_core.web.messages import MAX_FRAME_BYTES, BadMessage, RateLimit, error, parse

OUTBOX_LIMIT = 400
"""Frames waiting for a slow tab before kitchen frames are dropped (dialogue never is)."""


@dataclass
class ServerConfig:
    """What the server serves: which page, for whom, and how it is protected."""

    page: str  # "play", "study" or "replay"
    host: str = "127.0.0.1"
    port: int = 0
    token: str | None = None
    worker: Callable[[Callable[[dict[str, Any]], None]], Any] | None = None
    """Builds the per-tab worker (post, stop, run) for play and study."""
    allowed_kinds: frozenset[str] = frozenset()
    api: dict[str, Callable[..., Any]] = field(default_factory=dict)
    """Extra JSON GET routes (the replay's trial list and frames), name -> handler."""
    info: dict[str, Any] = field(default_factory=dict)
    """Sent to the page by /api/config."""


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def needs_token(host: str) -> bool:
    return not is_loopback(host)


def new_token() -> str:
    return secrets.token_urlsafe(18)


def bind(host: str, port: int) -> socket.socket:
    """Bind first, so port 0 gives a known free port before the app is built."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    sock.listen(128)  # connections wait in the backlog until uvicorn serves them
    return sock


def url(config: ServerConfig, path: str = "/") -> str:
    host = f"[{config.host}]" if ":" in config.host else config.host
    if host in ("0.0.0.0", "[::]"):
        host = socket.gethostname()
    query = f"?token={config.token}" if config.token else ""
    return f"http://{host}:{config.port}{path}{query}"


def _allowed_host(config: ServerConfig, host_header: str | None) -> bool:
    """Loopback servers answer only to loopback names (no DNS rebinding)."""
    if not is_loopback(config.host):
        return True
    if not host_header:
        return False
    name = urlsplit("//" + host_header).hostname or ""
    return is_loopback(name)


def _origin_ok(origin: str | None, host_header: str | None) -> bool:
    """A WebSocket is accepted only from a page of this server (same origin)."""
    if not origin or not host_header:
        return False
    parts = urlsplit(origin)
    return parts.scheme in ("http", "https") and parts.netloc == host_header


def create_app(config: ServerConfig) -> Any:
    require_web()
    from fastapi import FastAPI, Request, WebSocket
    from fastapi.responses import HTMLResponse, JSONResponse
    from fastapi.staticfiles import StaticFiles

    app = FastAPI(docs_url=None, redoc_url=None, openapi_url=None)
    static = resources.files("hrtml_core.web") / "static"

    def token_ok(query: Any) -> bool:
        return config.token is None or secrets.compare_digest(
            str(query.get("token", "")), config.token)

    @app.middleware("http")
    async def guard(request: Request, call_next: Any) -> Any:
        if not _allowed_host(config, request.headers.get("host")):
            return JSONResponse({"error": "unknown host"}, status_code=421)
        if not request.url.path.startswith("/static/") and not token_ok(request.query_params):
            return JSONResponse({"error": "a valid ?token= is required"}, status_code=403)
        return await call_next(request)

    @app.get("/", response_class=HTMLResponse)
    async def page() -> str:
        return (static / "index.html").read_text(encoding="utf-8")

    @app.get("/api/config")
    async def api_config() -> dict[str, Any]:
        return {"page": config.page, **config.info}

    for name, handler in config.api.items():
        def route(handler: Callable[..., Any] = handler) -> Callable[..., Any]:
            async def endpoint(request: Request) -> Any:
                params = dict(request.query_params)
                params.pop("token", None)
                try:
                    return await asyncio.to_thread(handler, **params)
                except (BadMessage, LookupError, ValueError, TypeError) as exc:
                    return JSONResponse({"error": str(exc)}, status_code=400)
            return endpoint
        app.get(f"/api/{name}")(route())

    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        headers = websocket.headers
        if not (token_ok(websocket.query_params) and _allowed_host(config, headers.get("host"))
                and _origin_ok(headers.get("origin"), headers.get("host"))):
            await websocket.close(code=1008, reason="origin or token not allowed")
            return
        if config.worker is None:
            await websocket.close(code=1003, reason="this page has no live channel")
            return
        await websocket.accept()
        await _serve_tab(websocket, config)

    return app


async def _serve_tab(websocket: Any, config: ServerConfig) -> None:
    """Run one tab: its worker on a thread, its frames out, its messages in (checked)."""
    from starlette.websockets import WebSocketDisconnect

    loop = asyncio.get_running_loop()
    outbox: asyncio.Queue[dict[str, Any] | None] = asyncio.Queue()

    def emit(message: dict[str, Any]) -> None:
        if message.get("type") == "state" and outbox.qsize() > OUTBOX_LIMIT:
            return  # a tab that does not read loses kitchen frames, never dialogue
        try:
            loop.call_soon_threadsafe(outbox.put_nowait, message)
        except RuntimeError:
            pass  # the server is shutting down

    worker = config.worker(emit)
    thread = threading.Thread(target=_run_worker, args=(worker, emit), daemon=True,
                              name="hrtml-tab")
    thread.start()

    async def send() -> None:
        while (message := await outbox.get()) is not None:
            await websocket.send_json(message)

    sender = asyncio.create_task(send())
    limit = RateLimit()
    try:
        while True:
            data = await websocket.receive()
            if data["type"] == "websocket.disconnect":
                break
            raw = data.get("text")
            if raw is None:
                raw = data.get("bytes") or b""
            if not limit.allow():
                if limit.flooding:
                    await websocket.send_json(error("too many messages: closing"))
                    await websocket.close(code=1008, reason="message flood")
                    break
                if limit.should_warn():
                    await websocket.send_json(error("too many messages: some were dropped"))
                continue
            try:
                message = parse(raw, config.allowed_kinds)
            except BadMessage as exc:
                await websocket.send_json(error(str(exc)))
                continue
            if not worker.post(message):
                await websocket.send_json(error("busy: message dropped"))
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        worker.stop()
        await asyncio.to_thread(thread.join, 10)
        outbox.put_nowait(None)
        sender.cancel()


def _run_worker(worker: Any, emit: Callable[[dict[str, Any]], None]) -> None:
    from hrtml_core.errors import HrtmlError

    try:
        worker.run()
    except HrtmlError as exc:
        emit(error(str(exc)))
    except Exception as exc:  # noqa: BLE001 - a tab's failure must not take the server down
        emit(error(f"internal error: {type(exc).__name__}: {exc}"))
        import traceback

        traceback.print_exc()


def serve(config: ServerConfig, *, open_browser: bool, echo: Callable[[str], None],
          path: str = "/") -> None:
    """Bind, print the address, open the browser unless told not to, serve until ^C."""
    require_web()
    import uvicorn

    sock = bind(config.host, config.port)
    config.port = sock.getsockname()[1]
    app = create_app(config)
    address = url(config, path)
    if needs_token(config.host):
        echo(f"warning: serving on {config.host}, reachable from other machines; "
             "the address below carries this run's token")
    echo(f"hrtml {config.page}: {address}")
    if open_browser:
        import webbrowser

        threading.Timer(0.5, webbrowser.open, args=(address,)).start()
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", ws_max_size=MAX_FRAME_BYTES,
                                           lifespan="off"))
    server.run(sockets=[sock])
