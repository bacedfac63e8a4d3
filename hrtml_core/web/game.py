"""The one place the web layer builds and drives a Session and opens the Store.

Why one module: everything the browser needs from the Session and the
Store goes through here, so the rest of the web layer knows neither.

A `Game` is one trial for one browser tab, run on its own thread: the tab's
WebSocket posts validated messages into its inbox, and the game calls
`emit(dict)` for every frame and line of dialogue it wants the page to see.
The loop runs on the wall clock at the layout's tick rate; LLM calls run
beside it (`SessionConfig(virtual_clock=False)`), and the game pauses while
the chat box is open or the robot waits for an answer.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from pydantic import BaseModel, Field

from hrtml_core.framework.humans import HumanView, RobotMessage
from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.text import clean_message
from hrtml_core.web.view import graph_json, layout_json, state_json

PERSON = "person"
"""`TrialInfo.human` of a trial played by a person in the browser (not a simulation)."""

KEY_QUEUE = 3
"""Key presses kept ahead of the clock; older ones are dropped, so holding a key never lags."""

Emit = Callable[[dict[str, Any]], None]


class GameSettings(BaseModel):
    """What a tab plays: the trial's settings and where it is recorded."""

    layout: str = "easy"
    mode: str = "passive"
    llm: str = "rules"
    planner: str = "greedy-dfs"
    seconds: float | None = Field(default=None, gt=0)
    participant: str | None = None
    seed: int = 0
    judge: bool = False
    """Also have the backend judge subtask status (logged against the events)."""
    show_sources: bool = True
    """Say under each robot message who answered it (the backend, or the rules fallback
    in its place): `hrtml play` does; a study hides it from participants."""
    db: str | None = None
    tags: dict[str, Any] = Field(default_factory=dict)
    """Kept in the trial's `TrialInfo.extra` (e.g. which study step it is)."""


class BrowserHuman:
    """A `HumanSource` fed by a browser tab: keys queue up, one action per tick."""

    def __init__(self, emit: Emit, show_sources: bool = True) -> None:
        self.emit = emit
        self.show_sources = show_sources
        self._keys: deque[str] = deque(maxlen=KEY_QUEUE)
        self._lock = threading.Lock()

    def push(self, action: str) -> None:
        with self._lock:
            self._keys.append(action)

    def clear(self) -> None:
        with self._lock:
            self._keys.clear()

    def act(self, view: HumanView) -> str:
        with self._lock:
            return self._keys.popleft() if self._keys else "stay"

    def take_messages(self, view: HumanView) -> list[str]:
        return []  # chat reaches the session through Game, on the loop's thread

    def hear(self, message: RobotMessage) -> None:
        frame = {"type": "message", "sender": "robot", "kind": message.kind,
                 "text": message.text, "awaiting": message.awaiting, "tick": message.tick}
        if self.show_sources and message.answered_by:
            frame["answered_by"] = message.answered_by
        self.emit(frame)


def _signature(graph: Any, full: bool = False) -> tuple | None:
    """What the page (full) or a replay (status and assignee) needs to see change."""
    if graph is None:
        return None
    if full:
        return tuple((s.id, s.name, s.status.value, s.assignee, s.preferred, s.notes,
                      tuple(s.parents)) for s in graph.subtasks)
    return tuple((s.id, s.status.value, s.assignee) for s in graph.subtasks)


class _Sink:
    """The store as the session sees it, plus what the web adds to a trial.

    It tags the trial's settings, and stores the graph whenever a subtask's status
    or assignee changes (reason "status"), so a replay shows the graph at every tick.
    """

    def __init__(self, store: Any, tags: dict[str, Any]) -> None:
        self.store = store
        self.tags = tags
        self.graph: Callable[[], Any] = lambda: None
        self._last: tuple | None = None

    def start_trial(self, info: Any) -> int:
        info.extra.update(self.tags)
        return self.store.start_trial(info)

    def record_tick(self, trial_id: int, record: Any) -> None:
        from hrtml_core.store import RevisionRow

        graph = self.graph()
        sig = _signature(graph)
        if sig != self._last and graph is not None and not record.revisions:
            record.revisions.append(RevisionRow(reason="status", graph=graph.to_json()))
        self._last = sig
        self.store.record_tick(trial_id, record)

    def finish_trial(self, trial_id: int, score: int, soups: int, status: str = "finished"
                     ) -> None:
        self.store.finish_trial(trial_id, score, soups, status=status)


def open_store(db: str) -> Any:
    """A Store for the calling thread (sqlite connections stay on their thread)."""
    from hrtml_core.store import Store

    return Store(db)


def check_settings(settings: GameSettings, pm: HrtmlPluginManager) -> None:
    """Fail early, with the core's own message, on an unknown layout, mode or planner."""
    from hrtml_core.kitchen.layout_files import load_layout

    load_layout(settings.layout)
    pm.registry("feedback_mode").get(settings.mode)
    pm.registry("planner").get(settings.planner)


def describe_backend(llm: str, pm: HrtmlPluginManager) -> tuple[str, str]:
    """The backend `--llm` names (auto resolved once) and a line saying which it is."""
    if llm == "rules":
        return "rules", "rules (no model: answers from the game's structure)"
    from hrtml_core.reasoning.select import choose

    choice = choose(llm, pm)
    return choice.value, choice.describe()


def offer(inbox: queue.Queue[Any], message: Any) -> bool:
    """Queue a message for a tab's worker; False when its inbox is full (dropped)."""
    try:
        inbox.put_nowait(message)
        return True
    except queue.Full:
        return False


class Game:
    """One trial for one tab. `run()` plays it on the calling thread and returns its end."""

    def __init__(self, settings: GameSettings, emit: Emit, pm: HrtmlPluginManager,
                 store: Any | None = None) -> None:
        self.settings = settings
        self.pm = pm
        self.emit = emit
        self.human = BrowserHuman(emit, show_sources=settings.show_sources)
        self.inbox: queue.Queue[Any] = queue.Queue(maxsize=1024)
        self.store = store
        self.session: Any = None
        self.paused = False
        self.lateness_ms: list[float] = []
        self.status = "running"
        self.trial_id: int | None = None
        self._stop = threading.Event()
        self._graph_sig: tuple | None = None

    # -- from the WebSocket side (any thread) ---------------------------------
    def post(self, message: Any) -> bool:
        """Queue a validated client message; False when the inbox is full (dropped)."""
        return offer(self.inbox, message)

    def stop(self) -> None:
        """The tab went away: end the trial as abandoned at the next chance."""
        self._stop.set()
        self.post(None)

    # -- the loop (its own thread) ----------------------------------------------
    def run(self) -> dict[str, Any]:
        from hrtml_core.framework.session import Session, SessionConfig

        own = self.store is None and self.settings.db is not None
        store = open_store(self.settings.db) if own else self.store
        try:
            sink = _Sink(store, {"ui": "web", **self.settings.tags}) if store is not None \
                else None
            s = self.settings
            config = SessionConfig(layout=s.layout, mode=s.mode, backend=s.llm,
                                   planner=s.planner, human=PERSON, participant=s.participant,
                                   seed=s.seed, seconds=s.seconds, virtual_clock=False,
                                   judge=s.judge)
            self.session = Session(config, self.human, pm=self.pm, sink=sink)
            if sink is not None:
                sink.graph = lambda: self.session.coordinator.graph
            self.session.start()
            self.trial_id = self.session.trial_id
            self._emit_start()
            try:
                self._loop()
            except BaseException:
                self._finish("crashed", store)
                raise
            self._finish("abandoned" if self._stop.is_set() and not self.session.done
                         else "finished", store)
        finally:
            if own and store is not None:
                store.close()
        return self.result()

    def result(self) -> dict[str, Any]:
        s = self.session
        return {"type": "end", "status": self.status, "trial_id": self.trial_id,
                "score": s.score if s else 0, "soups": s.soups if s else 0,
                "ticks": s.state.timestep if s else 0}

    def _loop(self) -> None:
        s = self.session
        tick_s = s.layout.trial.tick_seconds
        next_at = time.perf_counter()
        while not self._stop.is_set() and not s.done:
            while (remaining := next_at - time.perf_counter()) > 0:
                try:
                    message = self.inbox.get(timeout=remaining)
                except queue.Empty:
                    break
                if message is not None:
                    self._handle(message)
                if self._stop.is_set():
                    return
            late_ms = max(0.0, time.perf_counter() - next_at) * 1000
            next_at += tick_s
            if self.paused or s.conversation_open:
                s.wait()  # the kitchen waits; an answer may arrive meanwhile
            else:
                self.lateness_ms.append(late_ms)
                s.tick()
            self._emit_state()

    def _handle(self, message: Any) -> None:
        s = self.session
        kind = message.type
        if kind == "key":
            if not (self.paused or s.conversation_open):
                self.human.push(message.action)
        elif kind == "open_chat":
            if s.mode.human_can_chat():
                self.paused = True
                self.human.clear()
            else:
                self.emit({"type": "notice", "text": "The robot does not talk in this mode."})
        elif kind in ("chat", "answer"):
            text = clean_message(message.text if kind == "chat" else message.value)
            if not s.mode.human_can_chat():
                self.emit({"type": "notice", "text": "The robot does not talk in this mode."})
                return
            if not text:  # nothing to say: the game goes on, the tab is told why
                self.emit({"type": "notice", "text": "Empty message ignored."})
                self.paused = False
                self._emit_state()
                return
            self.emit({"type": "message", "sender": "human", "kind": kind, "text": text,
                       "tick": s.state.timestep, "awaiting": False})
            self.paused = False
            s.say(text)
        elif kind == "resume":
            if s.conversation_open:
                s.dismiss()
            self.paused = False
        self._emit_state()

    def _finish(self, status: str, store: Any) -> None:
        """Close the trial: finished, crashed, or abandoned (the tab closed mid-trial)."""
        self.status = status
        self.session.finish(status)
        self.emit(self.result())

    # -- frames ---------------------------------------------------------------
    def _frame(self) -> dict[str, Any]:
        s = self.session
        frame = {"type": "state", "state": state_json(s.layout, s.state, score=s.score,
                                                      ticks_total=s.ticks_total),
                 "paused": bool(self.paused or s.conversation_open),
                 "conversation_open": bool(s.conversation_open),
                 "instruction": s.shown_instruction}
        sig = _signature(s.coordinator.graph, full=True)
        if sig != self._graph_sig:
            frame["graph"] = graph_json(s.coordinator.graph)
            self._graph_sig = sig
        return frame

    def _emit_start(self) -> None:
        s = self.session
        self.emit({"type": "start", "layout": layout_json(s.layout), "mode": s.config.mode,
                   "can_chat": bool(s.mode.human_can_chat()),
                   "backend": s.backend.name,
                   "trial_id": self.trial_id, "seconds": s.seconds})
        self._emit_state()

    def _emit_state(self) -> None:
        self.emit(self._frame())


def replay_kitchen(layout_name: str) -> tuple[Any, Any]:
    """The layout and a fresh kitchen for re-stepping a stored trial."""
    from hrtml_core.kitchen.layout_files import load_layout
    from hrtml_core.kitchen.rules import Kitchen

    layout = load_layout(layout_name)
    return layout, Kitchen(layout)
