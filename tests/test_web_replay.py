"""`hrtml replay`: frames re-stepped from the store match the trial; the page scrubs."""

from __future__ import annotations

import random

import pytest
from helpers import built_in_pm
from webtools import browser, need_browser, server, shots, wait_for

from hrtml_core.framework.humans import ScriptedHuman
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen.actions import ACTIONS
from hrtml_core.store import Store
from hrtml_core.web import WebError
from hrtml_core.web.replay import check, frames
from hrtml_core.web.view import state_json


def _recorded(db, seconds: float = 8.0, mode: str = "superactive") -> Session:
    rng = random.Random(3)
    human = ScriptedHuman(actions=[rng.choice(ACTIONS) for _ in range(400)],
                          messages={5: "I will get the onions"})
    with Store(db) as store:
        session = Session(SessionConfig(layout="easy", mode=mode, seconds=seconds), human,
                          pm=built_in_pm(), sink=store)
        session.run()
    return session


def test_replayed_frames_match_the_recorded_trial(tmp_path):
    db = tmp_path / "r.db"
    session = _recorded(db)
    data = frames(str(db), session.trial_id)
    assert data["consistent"]
    assert len(data["frames"]) == session.state.timestep + 1
    assert data["frames"][-1] == state_json(session.layout, session.state, score=session.score,
                                            ticks_total=session.ticks_total)
    assert data["graphs"] and data["graphs"][0]["frame"] == 0
    assert any(m["text"] == "I will get the onions" for m in data["messages"])


def test_replay_errors_are_one_line(tmp_path):
    with pytest.raises(WebError, match="no store"):
        check(str(tmp_path / "missing.db"), None)
    db = tmp_path / "r.db"
    Store(db).close()
    with pytest.raises(WebError, match="no trials"):
        check(str(db), None)
    session = _recorded(db, seconds=2)
    assert check(str(db), None) == session.trial_id
    with pytest.raises(WebError, match="no trial 99"):
        check(str(db), 99)


def test_replay_in_the_browser(tmp_path):
    need_browser()
    out = shots("replay")
    db = tmp_path / "r.db"
    first = _recorded(db, seconds=3, mode="passive")
    session = _recorded(db, seconds=10)
    last = session.state.timestep
    with server("replay", str(db), cwd=tmp_path) as srv, browser() as b:
        page = b.new_page(viewport={"width": 1300, "height": 900})
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(srv.url)
        wait_for(page, f"window.hrtml.replay && window.hrtml.replay.trial.id === "
                       f"{session.trial_id}")
        assert page.evaluate("window.hrtml.frame") == 0
        page.screenshot(path=out / "1-start.png")
        page.locator("#scrubber").fill(str(last // 2))
        wait_for(page, f"window.hrtml.frame === {last // 2}")
        mid = page.evaluate("window.hrtml.state")
        assert mid == page.evaluate(f"window.hrtml.replay.frames[{last // 2}]")
        page.screenshot(path=out / "2-middle.png")
        page.locator("#scrubber").fill(str(last))
        wait_for(page, f"window.hrtml.frame === {last}")
        assert page.locator("#score").inner_text() == str(session.score)
        shown = page.locator("#messages .msg").count()
        assert shown == len(frames(str(db), session.trial_id)["messages"]) > 0
        assert page.locator("#graph .node").count() > 0
        page.screenshot(path=out / "3-end.png")
        page.locator("#scrubber").fill("0")
        page.select_option("#speed", "8")
        page.click("#play-pause")
        wait_for(page, "window.hrtml.frame >= 10", timeout=10)
        page.click("#play-pause")
        assert page.evaluate("window.hrtml.playing") is False
        page.select_option("#trial-select", str(first.trial_id))
        wait_for(page, f"window.hrtml.replay.trial.id === {first.trial_id}")
        assert not errors, errors
