"""`hrtml play` in a real browser: keys move the chef, chat pauses, the robot answers."""

from __future__ import annotations

import importlib.util
import os
import sys
import time

import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeout
from webtools import browser, need_browser, server, shots, wait_for

from hrtml_core.store import Store

sys.path.insert(0, os.path.dirname(__file__))
from openai_stub_server import Reply, StubServer

HUMAN = "window.hrtml.state && window.hrtml.state.chefs.find(c => c.role === 'human')"


def _press_until(page, key: str, expression: str, tries: int = 6) -> None:
    """Press a key (one action per tick) until the page shows its effect."""
    for _ in range(tries):
        page.keyboard.press(key)
        try:
            page.wait_for_function(expression, timeout=1500)
            return
        except PlaywrightTimeout:
            continue
    raise AssertionError(f"{expression} never held after pressing {key} {tries} times")


def test_play_in_the_browser(tmp_path):
    need_browser()
    out = shots("play")
    db = tmp_path / "play.db"
    with server("play", "--layout", "easy", "--mode", "passive", "--seconds", "12",
                "--db", str(db), cwd=tmp_path) as srv, browser() as b:
        page = b.new_page(viewport={"width": 1300, "height": 900})
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(srv.url)
        start = wait_for(page, HUMAN)
        assert (start["x"], start["y"]) == (4, 3)
        page.screenshot(path=out / "1-start.png")
        page.locator("#kitchen").focus()
        # Walk to the onion dispenser on the right (6, 2) and pick an onion up.
        _press_until(page, "ArrowUp", f"({HUMAN}).y === 2")
        _press_until(page, "d", f"({HUMAN}).x === 5")
        _press_until(page, "ArrowRight", f"({HUMAN}).facing[0] === 1")
        _press_until(page, " ", f"({HUMAN}).held && ({HUMAN}).held.name === 'onion'")
        page.screenshot(path=out / "2-onion.png")
        # Opening the chat pauses the game.
        page.locator("#chat-input").click()
        wait_for(page, "window.hrtml.paused === true")
        tick = page.evaluate("window.hrtml.state.tick")
        time.sleep(1.0)
        assert page.evaluate("window.hrtml.state.tick") == tick
        assert page.locator("#paused-note").is_visible()
        before = page.evaluate("JSON.stringify(window.hrtml.graph)")
        page.keyboard.type("I will get the onions, you get the dishes")
        page.screenshot(path=out / "3-typing.png")
        page.keyboard.press("Enter")
        wait_for(page, "document.querySelectorAll('.msg.robot').length > 0")
        wait_for(page, f"JSON.stringify(window.hrtml.graph) !== {before!r}")
        assert "onion" in page.locator(".msg.human").first.inner_text()
        # Under each robot message: who answered it.
        via = page.locator(".msg.robot .via").first.inner_text()
        assert via.startswith("answered by classify: rules"), via
        # Sending resumes the game.
        wait_for(page, "window.hrtml.paused === false")
        wait_for(page, f"window.hrtml.state.tick > {tick}")
        page.screenshot(path=out / "4-replied.png")
        # Open again and resume with Escape.
        page.locator("#chat-input").click()
        wait_for(page, "window.hrtml.paused === true")
        page.keyboard.press("Escape")
        wait_for(page, "window.hrtml.paused === false")
        # The trial ends on its own and is in the store.
        wait_for(page, "window.hrtml.ended !== null", timeout=30)
        page.screenshot(path=out / "5-end.png")
        ended = page.evaluate("window.hrtml.ended")
        assert not errors, errors
    assert ended["status"] == "finished"
    with Store(db) as store:
        (trial,) = store.trials()
        assert trial.status == "finished" and trial.human == "person"
        assert trial.ticks_done == trial.ticks_planned == 48
        assert trial.settings["extra"]["ui"] == "web"
        texts = [m.text for m in store.messages(trial.id)]
        assert any("onion" in t for t in texts)
        assert len(store.ticks(trial.id)) == 48


def test_play_says_when_the_rules_fallback_answered_instead(tmp_path, monkeypatch):
    """A model that answers nothing usable (`{}`): the panel says the rules fallback
    answered in its place, under the robot's reply (issue 11, honest output)."""
    need_browser()
    if importlib.util.find_spec("litellm") is None:
        pytest.skip("litellm not installed (pip install 'hrtml[openai]')")
    out = shots("play-fallback")
    with StubServer(default=Reply.chat("{}")) as model:
        monkeypatch.setenv("HRTML_LLM_BASE_URL", model.url)
        monkeypatch.delenv("OPENAI_API_KEY", raising=False)
        with server("play", "--layout", "easy", "--mode", "passive", "--seconds", "60",
                    "--llm", "stub-model", cwd=tmp_path) as srv, browser() as b:
            page = b.new_page(viewport={"width": 1300, "height": 900})
            page.goto(srv.url)
            wait_for(page, HUMAN, timeout=90)  # litellm loads, then 3 tries at the graph
            page.locator("#chat-input").click()
            page.keyboard.type("you take the onions")
            page.keyboard.press("Enter")
            wait_for(page, "document.querySelector('.msg.robot .via.fallback') !== null",
                     timeout=60)
            page.screenshot(path=out / "fallback.png")
            via = page.locator(".msg.robot .via.fallback").first.inner_text()
    assert "classify: litellm:stub-model failed (invalid), rules fallback answered" in via, via
    assert model.requests  # the model was asked first
