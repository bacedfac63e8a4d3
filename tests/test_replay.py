"""The replay backend re-runs a stored trial from its recorded answers, exactly."""

from __future__ import annotations

import json

import pytest
from helpers import Follower, built_in_pm
from hrtml_plugins.llm_backends.replay import ReplayBackend, ReplayError, ReplayExhausted
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.graph import SubtaskGraph, standard_subtasks
from hrtml_core.kitchen import Kitchen, load_layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import RequestKind, Situation
from hrtml_core.store import Store


def play(db, backend=None):
    human = Follower("easy", messages={5: "I prefer to get the onions",
                                       90: "can you bring the dishes"})
    store = Store(db)
    session = Session(SessionConfig(layout="easy", mode="passive"), human, pm=built_in_pm(),
                      sink=store, backend=backend)
    summary = session.run()
    return session, summary, store


def trace(store: Store, trial_id: int):
    ticks = [(t.tick, t.robot_action, t.human_action, t.reward, t.score)
             for t in store.ticks(trial_id)]
    events = [(e.tick, e.kind, e.chef, e.position, e.item, e.ingredients, e.points)
              for e in store.events(trial_id)]
    messages = [(m.tick, m.sender, m.kind, m.text) for m in store.messages(trial_id)]
    assignments = [(a.tick, a.chef, a.subtask_id, a.subtask_name, a.instruction)
                   for a in store.assignments(trial_id)]
    responses = [(c.tick, c.kind, json.dumps(c.response, sort_keys=True))
                 for c in store.backend_calls(trial_id)]
    return ticks, events, messages, assignments, responses


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    db = tmp_path_factory.mktemp("replay") / "trial.db"
    _, summary, store = play(db)
    assert summary.status == "finished" and summary.soups >= 1
    assert any(m.sender == "human" for m in store.messages(summary.trial_id))
    yield db, summary, trace(store, summary.trial_id)
    store.close()


def test_replay_reproduces_the_recorded_trial_exactly(recorded):
    db, original, expected = recorded
    backend = ReplayBackend(db, original.trial_id)
    backend.check_ready()
    _, summary, store = play(db, backend=backend)
    try:
        assert summary.trial_id != original.trial_id  # a new trial, in the same store
        got = trace(store, summary.trial_id)
        ticks, events, messages, assignments, responses = got
        assert len(ticks) == original.ticks == 240
        assert ticks == expected[0]  # the same actions, rewards and score every tick
        assert events == expected[1]
        assert messages == expected[2]
        assert assignments == expected[3]
        assert responses == expected[4]  # every answer was the recorded one
        assert (summary.score, summary.soups) == (original.score, original.soups)
        assert summary.fallbacks == 0 and backend.remaining == {} and not backend.missed
        calls = store.backend_calls(summary.trial_id)
        assert calls and {c.backend for c in calls} == {"replay"}
        assert {c.outcome for c in calls} == {"ok"}
    finally:
        store.close()


def test_replay_defaults_to_the_latest_trial_and_checks_its_arguments(recorded, tmp_path):
    db = recorded[0]
    latest = max(t.id for t in Store(db).trials())
    assert ReplayBackend(db).trial_id == latest
    with pytest.raises(ReplayError, match="no such store file"):
        ReplayBackend(tmp_path / "missing.db")
    with pytest.raises(ReplayError, match="cannot replay trial 999"):
        ReplayBackend(db, 999)
    with pytest.raises(ReplayError, match="no trials"):
        empty = tmp_path / "empty.db"
        Store(empty).close()
        ReplayBackend(empty)


def test_an_exhausted_replay_raises_and_the_reasoner_falls_back(recorded):
    db, original, _ = recorded
    backend = ReplayBackend(db, original.trial_id)
    layout = load_layout("easy")
    order = layout.orders[0]
    s = Situation(layout=layout, state=Kitchen(layout).reset(), costs=cost_table(layout),
                  order=order, graph=SubtaskGraph(standard_subtasks(layout, order), layout,
                                                  order),
                  robot=layout.robot, message="I prefer to get the onions")
    recorded_classify = [c for c in backend.recorded if c.kind == "classify_message"]
    assert recorded_classify  # the human's chat was classified
    reasoner = Reasoner(backend, fallback=RulesBackend())
    for _ in recorded_classify:
        result = reasoner.call(RequestKind.CLASSIFY, s)
        assert not result.record.fallback and result.record.backend == "replay"
    result = reasoner.call(RequestKind.CLASSIFY, s)
    assert result.record.fallback and result.record.outcome == "error"
    assert "no recorded classify_message answer left" in result.record.error
    assert backend.missed["classify_message"] >= 1
    with pytest.raises(ReplayExhausted):
        backend.complete(type("R", (), {"kind": RequestKind.CLASSIFY})())


def test_the_replayed_answers_are_the_stored_ones_not_the_rules(recorded, tmp_path):
    """Edit a recorded answer in the store: the replay says the edited words."""
    import sqlite3

    db, original, _ = recorded
    copy = tmp_path / "edited.db"
    source, conn = sqlite3.connect(db), sqlite3.connect(copy)
    source.backup(conn)  # WAL-safe copy
    source.close()
    with Store(copy) as store:  # the answer as stored (compact stores keep it by reference)
        call = next(c for c in store.backend_calls(original.trial_id)
                    if c.kind == "revise_graph")
    answer = call.response
    answer = json.loads(answer) if isinstance(answer, str) else answer
    answer["reply"] = "Replayed from the store."
    conn.execute("UPDATE backend_calls SET response_json = ?, response_ref = NULL WHERE id = ?",
                 (json.dumps(answer), call.id))  # inline, as a plain JSON object this time
    conn.commit()
    conn.close()
    _, summary, store = play(copy, backend=ReplayBackend(copy, original.trial_id))
    try:
        replies = [m.text for m in store.messages(summary.trial_id) if m.sender == "robot"]
        assert replies[0] == "Replayed from the store."
        assert summary.score == original.score
    finally:
        store.close()
