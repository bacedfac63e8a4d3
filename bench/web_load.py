"""Load on `hrtml play`'s server: N browser-like clients over real WebSockets.

The server runs in a child process on 127.0.0.1 (a free port), exactly as
`hrtml play` builds it, and keeps each tab's Game to read its tick lateness.
Each client plays its own session: a scripted human sends a key every tick
and a chat message every few seconds, and counts what comes back. At the end
it prints tick lateness p50/p99/max over all sessions, messages lost (chat
lines sent whose echo never came back, or keys refused) and the server's peak
resident memory. Target: p99 < 25 ms at 250 ms ticks, 0 lost, < 1 GB.

    python bench/web_load.py [--clients 20] [--seconds 30] [--chat-every 5]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing as mp
import resource
import statistics
import tempfile
import threading
import time
from pathlib import Path

SCRIPT = ["up", "right", "right", "interact", "left", "down", "left", "interact", "stay"]


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else 0.0


def _server(conn, db: str, seconds: float) -> None:
    import uvicorn

    from hrtml_core.plugins import get_plugin_manager
    from hrtml_core.web.app import play_server
    from hrtml_core.web.messages import MAX_FRAME_BYTES
    from hrtml_core.web.server import bind, create_app

    config, _ = play_server(get_plugin_manager(), layout="easy", mode="active", llm="rules",
                            planner="greedy-dfs", seconds=seconds, host="127.0.0.1", port=0,
                            db=db)
    games: list = []
    make = config.worker

    def worker(emit):
        game = make(emit)
        games.append(game)
        return game

    config.worker = worker
    sock = bind("127.0.0.1", 0)
    config.port = sock.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(create_app(config), log_level="warning",
                                           ws_max_size=MAX_FRAME_BYTES, lifespan="off"))

    def control() -> None:
        conn.send(config.port)
        conn.recv()  # "stop"
        late = [v for g in games for v in g.lateness_ms]
        conn.send({"lateness_ms": late, "sessions": len(games),
                   "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024})
        server.should_exit = True

    threading.Thread(target=control, daemon=True).start()
    server.run(sockets=[sock])


async def _client(port: int, k: int, seconds: float, chat_every: float) -> dict:
    from websockets.asyncio.client import connect

    stats = {"chats_sent": 0, "echoes": 0, "replies": 0, "frames": 0, "errors": 0}
    async with connect(f"ws://127.0.0.1:{port}/ws", origin=f"http://127.0.0.1:{port}",
                       max_size=None) as ws:

        async def read() -> None:
            async for raw in ws:
                m = json.loads(raw)
                if m["type"] == "state":
                    stats["frames"] += 1
                elif m["type"] == "message":
                    stats["echoes" if m["sender"] == "human" else "replies"] += 1
                elif m["type"] == "error":
                    stats["errors"] += 1

        reader = asyncio.create_task(read())
        start = time.monotonic()
        step, next_chat = k, start + chat_every * (1 + k / 20)
        while time.monotonic() - start < seconds:
            await ws.send(json.dumps({"type": "key", "action": SCRIPT[step % len(SCRIPT)]}))
            step += 1
            if time.monotonic() >= next_chat:
                await ws.send(json.dumps({"type": "chat",
                                          "text": f"client {k}: I will get the onions"}))
                stats["chats_sent"] += 1
                next_chat += chat_every
            await asyncio.sleep(0.25)
        await asyncio.sleep(1.0)  # let the last replies arrive
        reader.cancel()
    return stats


async def _clients(port: int, n: int, seconds: float, chat_every: float) -> list[dict]:
    return await asyncio.gather(*(_client(port, k, seconds, chat_every) for k in range(n)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--chat-every", type=float, default=5.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        db = str(Path(folder) / "load.db")
        parent, child = mp.Pipe()
        proc = mp.get_context("spawn").Process(target=_server,
                                               args=(child, db, args.seconds + 30))
        proc.start()
        try:
            port = parent.recv()
            t0 = time.monotonic()
            results = asyncio.run(_clients(port, args.clients, args.seconds, args.chat_every))
            wall = time.monotonic() - t0
            parent.send("stop")
            server = parent.recv()
        finally:
            proc.join(15)
            if proc.is_alive():
                proc.terminate()
    late = server["lateness_ms"]
    sent = sum(r["chats_sent"] for r in results)
    echoes = sum(r["echoes"] for r in results)
    lost = max(0, sent - echoes) + sum(r["errors"] for r in results)
    print(f"web load: {args.clients} clients x {args.seconds:g} s over WebSockets on 127.0.0.1 "
          f"(easy, active, rules backend, 250 ms ticks), {wall:.1f} s wall")
    print(f"  sessions {server['sessions']}, ticks {len(late)}, frames received "
          f"{sum(r['frames'] for r in results)}")
    print(f"  tick lateness ms: p50 {percentile(late, 0.5):.2f}  p99 {percentile(late, 0.99):.2f}"
          f"  max {max(late, default=0):.2f}  (mean {statistics.fmean(late or [0]):.2f})")
    print(f"  chat messages sent {sent}, echoed {echoes}, robot replies "
          f"{sum(r['replies'] for r in results)}; lost {lost}")
    print(f"  server peak resident memory {server['maxrss_mb']:.0f} MB")


if __name__ == "__main__":
    main()
