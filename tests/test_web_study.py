"""`hrtml study` in a real browser: one participant to the end, closing the browser once."""

from __future__ import annotations

import subprocess
import sys

from helpers import built_in_pm
from webtools import browser, need_browser, server, shots, wait_for

from hrtml_core.store import Store
from hrtml_core.web.study import load_protocol, plan, trial_order

ARGS = ("--participant", "P01", "--layouts", "easy", "--modes", "passive,active",
        "--seconds", "3")


def _title(page) -> str:
    return page.locator("#study h1").inner_text()


def _wait_title(page, text: str) -> None:
    wait_for(page, f"document.querySelector('#study h1') && "
                   f"document.querySelector('#study h1').textContent.includes({text!r}) && "
                   "!document.getElementById('study').hidden", timeout=20)


def _play_step(page, title_next: str) -> None:
    page.click("#next")
    wait_for(page, "window.hrtml.state && !document.getElementById('game').hidden")
    wait_for(page, "window.hrtml.ended !== null", timeout=20)
    _wait_title(page, title_next)


def _rate(page, values=(5, 6, 4, 3)) -> None:
    for qid, v in zip(("satisfaction", "engagement", "trust", "intelligence"), values,
                      strict=True):
        page.check(f"#q-{qid} input[value='{v}']")
    page.click("#next")


def test_a_participant_walks_through_the_study_and_resumes(tmp_path):
    need_browser()
    out = shots("study")
    db = tmp_path / "study.db"
    proto = load_protocol(built_in_pm(), layouts="easy", modes="passive,active", seconds=3)
    order = trial_order(proto, "P01")
    assert trial_order(proto, "P01") == order  # seeded by the participant id
    args = (*ARGS, "--db", str(db))
    with server("study", *args, cwd=tmp_path) as srv, browser() as b:
        page = b.new_page(viewport={"width": 1300, "height": 900})
        page.goto(srv.url)
        _wait_title(page, "Welcome")
        page.screenshot(path=out / "1-welcome.png")
        page.click("#next")  # no consent yet
        wait_for(page, "document.getElementById('page-note').textContent.length > 0")
        page.check("#q-consent input")
        page.click("#next")
        _wait_title(page, "About you")
        page.fill("#q-age input", "29")
        page.check("#q-gender input[value='female']")
        page.check("#q-gaming_hours input[value='1-10']")
        page.check("#q-llm_familiarity input[value='6']")
        page.check("#q-embodied_familiarity input[value='3']")
        page.screenshot(path=out / "2-demographics.png")
        page.click("#next")
        _wait_title(page, "Practice 1 of 2")
        _play_step(page, "Practice 2 of 2")
        _play_step(page, "Game 1 of 2")
        _play_step(page, "About game 1 of 2")
        page.screenshot(path=out / "3-rating.png")
        _rate(page)
        _wait_title(page, "Game 2 of 2")
        page.click("#next")
        wait_for(page, "window.hrtml.state && window.hrtml.state.tick > 2")
        page.screenshot(path=out / "4-closing-midway.png")
        page.close()  # the participant closes the browser in the middle of a game
    with Store(db) as store:
        statuses = [t.status for t in store.trials(participant="P01")]
    assert statuses == ["finished"] * 3 + ["abandoned"]
    with server("study", *args, cwd=tmp_path) as srv, browser() as b:
        page = b.new_page(viewport={"width": 1300, "height": 900})
        page.goto(srv.url)
        _wait_title(page, "Game 2 of 2")  # resumed where they were
        _play_step(page, "About game 2 of 2")
        _rate(page, (2, 3, 4, 5))
        _wait_title(page, "Last questions")
        page.check("#q-preferred\\:easy input[value='active']")
        page.fill("#q-improve textarea", "Explain why before suggesting.")
        page.screenshot(path=out / "5-final.png")
        page.click("#next")
        wait_for(page, "document.getElementById('finished') !== null")
        page.screenshot(path=out / "6-finished.png")
    with server("study", *args, cwd=tmp_path) as srv, browser() as b:
        page = b.new_page()
        page.goto(srv.url)
        text = wait_for(page, "document.getElementById('finished') && "
                              "document.getElementById('finished').textContent")
        assert "finished" in text
    with Store(db) as store:
        answers = {(a.trial_id, a.question_id): a.answer
                   for a in store.survey_answers(participant="P01")}
        trials = {t.settings["extra"]["study_step"]: t for t in
                  store.trials(participant="P01", status="finished")}
    assert answers[(None, "consent")] == "yes" and answers[(None, "age")] == 29
    assert answers[(None, "gender")] == "female"
    assert answers[(None, "gaming_hours")] == "1-10"
    assert answers[(None, "llm_familiarity")] == 6
    assert answers[(None, "embodied_familiarity")] == 3
    assert answers[(None, "preferred:easy")] == "active"
    assert answers[(None, "improve")] == "Explain why before suggesting."
    first, second = (trials[f"trials:{lay}:{mode}"].id for lay, mode in order)
    assert [answers[(first, q)] for q in ("satisfaction", "engagement", "trust",
                                          "intelligence")] == [5, 6, 4, 3]
    assert [answers[(second, q)] for q in ("satisfaction", "engagement", "trust",
                                           "intelligence")] == [2, 3, 4, 5]
    assert set(trials) == {s.id for s in plan(proto, "P01") if s.kind == "trial"}
    assert all(t.human == "person" for t in trials.values())
    listing = subprocess.run([sys.executable, "-m", "hrtml_core.cli", "study", "--list",
                              "--db", str(db), "--layouts", "easy", "--modes",
                              "passive,active"], capture_output=True, text=True, check=True)
    assert "P01" in listing.stdout and "finished" in listing.stdout
