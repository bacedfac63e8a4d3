"""Bad input over the WebSocket: each gets a clear error or a close; the server lives on."""

from __future__ import annotations

import json
import time

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("websockets")

from websockets.exceptions import ConnectionClosed, InvalidStatus
from webtools import recv_until, server, ws_connect

from hrtml_core.store import Store
from hrtml_core.web.messages import BadMessage, RateLimit, parse


@pytest.fixture(scope="module")
def srv(tmp_path_factory):
    folder = tmp_path_factory.mktemp("web-input")
    with server("play", "--seconds", "60", "--db", str(folder / "p.db"), cwd=folder) as s:
        s.db = folder / "p.db"
        yield s


def _errors_after(ws, raw) -> str:
    ws.send(raw)
    return recv_until(ws, "error", timeout=5)[-1]["text"]


@pytest.mark.parametrize("raw, expected", [
    ("{not json", "malformed JSON"),
    (json.dumps({"type": "key", "action": 5}), "invalid message: key.action"),
    (json.dumps({"type": "key", "action": "jump"}), "invalid message: key.action"),
    (json.dumps({"type": "chat", "text": ""}), "invalid message: chat.text"),
    (json.dumps({"type": "chat", "text": "hi", "extra": 1}), "invalid message"),
    (json.dumps({"type": "explode"}), "unknown message type"),
    (json.dumps({"nothing": True}), "invalid message"),
    (json.dumps([1, 2, 3]), "invalid message"),
    (json.dumps({"type": "survey", "question": "q", "value": 1}), "not accepted here"),
])
def test_bad_messages_get_an_error_and_the_tab_goes_on(srv, raw, expected):
    with ws_connect(srv) as ws:
        recv_until(ws, "start")
        assert expected in _errors_after(ws, raw)
        ws.send(json.dumps({"type": "key", "action": "up"}))  # still served
        assert recv_until(ws, "state", timeout=5)


def test_a_megabyte_message_is_refused_with_an_error(srv):
    with ws_connect(srv) as ws:
        recv_until(ws, "start")
        text = _errors_after(ws, json.dumps({"type": "chat", "text": "x" * (1 << 20)}))
        assert "message too large" in text
        assert recv_until(ws, "state", timeout=5)


def test_a_flood_is_throttled_then_closed_and_other_tabs_keep_playing(srv):
    with ws_connect(srv) as calm, ws_connect(srv) as flood:
        recv_until(calm, "start")
        recv_until(flood, "start")
        started = time.monotonic()
        sent = 0
        try:
            while sent < 1000 and time.monotonic() - started < 5:
                flood.send(json.dumps({"type": "key", "action": "left"}))
                sent += 1
                if sent % 100 == 0:
                    time.sleep(0.1)  # about 1,000 a second
        except ConnectionClosed:
            pass
        seen, closed = [], None
        deadline = time.monotonic() + 10
        try:
            while time.monotonic() < deadline:
                seen.append(json.loads(flood.recv(timeout=2)))
        except ConnectionClosed as exc:
            closed = exc
        except TimeoutError:
            pass
        assert closed is not None and closed.rcvd is not None and closed.rcvd.code == 1008
        texts = [m["text"] for m in seen if m["type"] == "error"]
        assert any("some were dropped" in t for t in texts)
        ticks = [m["state"]["tick"] for m in recv_until(calm, "state", 5) if m["type"] == "state"]
        time.sleep(0.6)
        later = [m for m in recv_until(calm, "state", 5) if m["type"] == "state"]
        assert later[-1]["state"]["tick"] > ticks[-1]
    assert srv.alive()


def test_a_second_tab_plays_its_own_trial(srv):
    with ws_connect(srv) as one, ws_connect(srv) as two:
        a = recv_until(one, "start")[-1]
        b = recv_until(two, "start")[-1]
        assert a["trial_id"] != b["trial_id"]
        two.send(json.dumps({"type": "chat", "text": "I get the onions"}))
        replies = [m for m in recv_until(two, "message", 5) if m["type"] == "message"]
        assert replies
        one.send(json.dumps({"type": "key", "action": "up"}))
        assert recv_until(one, "state", 5)


@pytest.mark.parametrize("origin", ["http://evil.example", "http://127.0.0.1:1",
                                    "null"])
def test_a_wrong_origin_is_refused(srv, origin):
    with pytest.raises(InvalidStatus) as info:
        ws_connect(srv, origin=origin).close()
    assert info.value.response.status_code == 403
    with ws_connect(srv) as ws:  # the server still serves the right origin
        assert recv_until(ws, "start")


def test_a_tab_that_disconnects_mid_trial_is_recorded_as_abandoned(srv):
    with ws_connect(srv) as ws:
        start = recv_until(ws, "start")[-1]
        for _ in range(8):
            recv_until(ws, "state", 5)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        with Store(srv.db) as store:
            trial = store.trial(start["trial_id"])
            if trial.status != "running":
                break
        time.sleep(0.2)
    with Store(srv.db) as store:
        trial = store.trial(start["trial_id"])
        ticks = store.ticks(trial.id)
    assert trial.status == "abandoned"
    assert 5 <= trial.ticks_done < trial.ticks_planned
    assert [t.tick for t in ticks] == list(range(trial.ticks_done))
    assert srv.alive()


def test_parse_and_rate_limit_units():
    with pytest.raises(BadMessage, match="malformed"):
        parse(b"\xff\xfe")
    assert parse('{"type": "answer", "value": "yes"}').value == "yes"
    now = [0.0]
    limit = RateLimit(rate=10, burst=5, clock=lambda: now[0])
    assert sum(limit.allow() for _ in range(20)) == 5
    now[0] += 1.0
    assert sum(limit.allow() for _ in range(20)) == 5  # refilled up to the burst
    assert not limit.flooding


def test_token_is_required_off_loopback():
    from fastapi.testclient import TestClient

    from hrtml_core.web.server import ServerConfig, create_app, needs_token, url

    assert needs_token("0.0.0.0") and needs_token("192.168.1.2")
    assert not needs_token("127.0.0.1") and not needs_token("localhost")
    config = ServerConfig(page="play", host="127.0.0.1", port=8000, token="s3cret")
    assert url(config).endswith("/?token=s3cret")
    client = TestClient(create_app(config), base_url="http://127.0.0.1:8000")
    assert client.get("/").status_code == 403
    assert client.get("/?token=wrong").status_code == 403
    assert client.get("/?token=s3cret").status_code == 200
    assert client.get("/api/config?token=s3cret").json()["page"] == "play"
    assert client.get("/static/app.js").status_code == 200
    rebinding = TestClient(create_app(ServerConfig(page="play")),
                           base_url="http://attacker.example")
    assert rebinding.get("/").status_code == 421
