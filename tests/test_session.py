"""Whole trials: a scripted human and the robot cook, talk, and everything is stored."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from helpers import Follower, built_in_pm

from hrtml_core.framework.humans import ScriptedHuman
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen import EventKind, load_layout
from hrtml_core.store import Store

ROOT = Path(__file__).resolve().parents[1]


def run(layout="easy", mode="passive", human=None, store=None, **kw):
    session = Session(SessionConfig(layout=layout, mode=mode, **kw),
                      human or Follower(layout), pm=built_in_pm(), sink=store)
    return session, session.run()


def test_scripted_human_and_robot_serve_correct_soups_on_easy(tmp_path):
    store = Store(tmp_path / "t.db")
    _session, summary = run(store=store)
    assert summary.soups >= 1 and summary.score >= 53
    delivered = [e for e in store.events(summary.trial_id) if e.kind == "delivered"]
    assert delivered and all(e.points == 53 for e in delivered)  # correct soups, full value
    chefs = {e.chef for e in store.events(summary.trial_id) if e.kind == "added_to_pot"}
    assert chefs == {0, 1}  # both chefs cooked
    trial = store.trial(summary.trial_id)
    assert trial.status == "finished" and trial.score == summary.score
    assert len(store.ticks(summary.trial_id)) == summary.ticks == 240
    assert store.assignments(summary.trial_id) and store.backend_calls(summary.trial_id)
    assert store.revisions(summary.trial_id)[0].reason == "initial graph"


def test_handoff_message_changes_what_the_robot_does_next(tmp_path, pm):
    lay = load_layout("easy")
    counter = next(p for p in lay.positions if p.tile.value == "X"
                   and any(lay.is_free((p.x + dx, p.y + dy))
                           for dx, dy in ((0, 1), (0, -1), (1, 0), (-1, 0))))
    message = f"you put the onions on counter {counter.id} and I take them to the pot"
    human = ScriptedHuman(messages={0: message})
    store = Store(tmp_path / "h.db")
    session = Session(SessionConfig(layout="easy", mode="passive"), human, pm=built_in_pm(),
                      sink=store)
    for _ in range(60):
        session.tick()
    graph = session.coordinator.graph
    names = [s.name for s in graph.subtasks]
    assert f"Put onion on counter {counter.id}" in names
    events = [e for e in store.events(session.trial_id) if e.kind == "placed"]
    assert any(e.chef == lay.robot and e.position == counter.id and e.item == "onion"
               for e in events)
    assert not any(e.chef == lay.robot and e.kind == "added_to_pot"
                   for e in store.events(session.trial_id))
    msgs = store.messages(session.trial_id)
    assert msgs[0].sender == "human" and msgs[1].sender == "robot"


def test_unclear_message_pauses_until_answered(pm):
    human = ScriptedHuman(messages={3: "hmm"}, answers=[])
    session = Session(SessionConfig(layout="easy", mode="passive"), human, pm=built_in_pm())
    for _ in range(3):
        session.tick()
    session.tick()
    assert session.conversation_open and human.heard[-1].kind == "question"
    t = session.state.timestep
    for _ in range(5):
        session.tick()
    assert session.state.timestep == t  # the kitchen waits while the robot waits
    session.say("I prefer to get the onions")
    assert not session.conversation_open
    session.tick()
    assert session.state.timestep == t + 1
    prefs = [s for s in session.coordinator.graph.subtasks if s.preferred == "human"]
    assert prefs and all(s.item == "onion" for s in prefs)


def test_inactive_mode_has_no_language():
    human = ScriptedHuman(messages={1: "I will get the onions"})
    session, _summary = run(mode="inactive", human=human)
    assert all(s.preferred is None for s in session.coordinator.graph.subtasks)
    assert [m.kind for m in human.heard] == ["reply"]  # only the notice that it does not talk


def test_a_killed_trial_keeps_every_tick_up_to_the_kill(tmp_path):
    db = tmp_path / "crash.db"
    script = textwrap.dedent(f"""
        import sys
        from hrtml_core.framework.humans import ScriptedHuman
        from hrtml_core.framework.session import Session, SessionConfig
        from hrtml_core.plugins import get_plugin_manager
        from hrtml_core.store import Store
        store = Store({str(db)!r})
        from hrtml_core.plugins import get_plugin_manager
        s = Session(SessionConfig(layout="cramped_room", mode="passive"), ScriptedHuman(),
                    pm=get_plugin_manager(load_entry_points=False), sink=store, on_tick=lambda s: (print(s.state.timestep - 1, flush=True),
                                                    __import__("time").sleep(0.01)))
        s.run()
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    seen = []
    deadline = time.time() + 60
    while len(seen) < 30 and time.time() < deadline:
        line = proc.stdout.readline()
        if line.strip():
            seen.append(int(line))
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert len(seen) == 30
    store = Store(db)
    trial = store.trials()[0]
    ticks = [t.tick for t in store.ticks(trial.id)]
    assert ticks[: seen[-1] + 1] == list(range(seen[-1] + 1))
    assert len(ticks) <= seen[-1] + 2
    assert store.mark_crashed_trials() == [trial.id]
    assert store.trial(trial.id).status == "crashed"
    assert store.backend_calls(trial.id)


def test_delivery_builds_the_next_orders_graph_keeping_notes():
    human = Follower("easy", messages={0: "I prefer to get the onions"})
    session, summary = run(human=human)
    assert summary.soups >= 2
    assert session.coordinator.soups >= 2
    graph = session.coordinator.graph
    assert any(s.preferred == "human" and s.item == "onion" for s in graph.subtasks)


def test_session_events_reach_store_as_they_happen(tmp_path):
    store = Store(tmp_path / "e.db")
    _session, summary = run(layout="cramped_room", store=store)
    kinds = {e.kind for e in store.events(summary.trial_id)}
    assert {EventKind.PICKED.value, EventKind.ADDED_TO_POT.value,
            EventKind.STARTED_COOKING.value, EventKind.DELIVERED.value} <= kinds


# --- the restructured Session's contracts ----------------------------------------------

class _Recording:
    """A backend and a sink that note every call made to them."""

    def __init__(self) -> None:
        from hrtml_plugins.llm_backends.rules.backend import RulesBackend

        from hrtml_core.framework.sink import MemorySink

        self.calls: list[str] = []
        self.sink = MemorySink()
        rules, calls = RulesBackend(), self.calls

        class Backend(RulesBackend):
            def check_ready(self) -> None:
                calls.append("check_ready")

            def complete(self, request):
                calls.append(request.kind.value)
                return rules.complete(request)

        self.backend = Backend()


def test_building_a_session_does_no_io_and_asks_no_model():
    seen = _Recording()
    session = Session(SessionConfig(layout="easy", mode="passive"), ScriptedHuman(),
                      pm=built_in_pm(), sink=seen.sink, backend=seen.backend)
    assert seen.calls == [] and seen.sink.trials == [] and session.graph is None
    session.start()
    assert seen.calls[:2] == ["check_ready", "generate_graph"]
    assert len(seen.sink.trials) == 1 and session.trial_id == 1
    session.start()  # once only
    assert seen.calls.count("check_ready") == 1 and len(seen.sink.trials) == 1


def test_a_session_runs_without_a_store_into_a_memory_sink():
    from hrtml_core.framework.sink import MemorySink

    sink = MemorySink()
    session = Session(SessionConfig(layout="cramped_room", mode="passive", seconds=5),
                      Follower("cramped_room"), pm=built_in_pm(), sink=sink)
    summary = session.run()
    [trial] = sink.trials
    assert trial.status == "finished" and len(trial.ticks) == summary.ticks == 20
    assert [t.tick for t in trial.ticks] == list(range(20))


def test_prompts_are_told_the_ticks_left_of_this_trial_not_the_layouts():
    from hrtml_core.reasoning.context import build_context
    from hrtml_core.reasoning.requests import RequestKind

    session = Session(SessionConfig(layout="easy", mode="passive", seconds=30),
                      ScriptedHuman(), pm=built_in_pm())
    session.start()
    assert session.layout.trial.seconds != 30
    context = build_context(RequestKind.ASSIGN, session._situation())
    assert context.kitchen.ticks_left == session.ticks_total == 120


def test_the_managers_pick_reaches_the_human_only_as_a_shown_instruction():
    import dataclasses

    from hrtml_core.framework.humans import HumanView

    assert "suggested" not in {f.name for f in dataclasses.fields(HumanView)}
    shown = []

    class Watcher(ScriptedHuman):
        def act(self, view):
            shown.append(view.instruction)
            return "stay"

    for mode, instructs in (("passive", False), ("superactive", True)):
        shown.clear()
        session = Session(SessionConfig(layout="easy", mode=mode, seconds=10), Watcher(),
                          pm=built_in_pm())
        session.run()
        assert session.suggested is not None  # the Manager did pick a subtask for the human
        assert any(i is not None for i in shown) == instructs

def test_the_judge_option_asks_the_backend_beside_the_loop():
    def judged(judge: bool) -> int:
        session = Session(SessionConfig(layout="easy", mode="passive", seconds=15,
                                        judge=judge), Follower("easy"), pm=built_in_pm())
        session.run()
        assert session.manager.disagreements == []  # rules judge as the events do
        return session.calls
    assert judged(True) > judged(False)
