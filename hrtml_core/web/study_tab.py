"""One participant's study in one browser tab: pages, trials and ratings, in order.

The tab's worker runs on its own thread with its own Store connection. It
sends the current step, stores every answer the moment it arrives (checked
against the question), and plays trials through `Game` on the same thread.
A second tab for a participant who is already open is refused.
"""

from __future__ import annotations

import queue
import threading
from typing import Any

from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.web.game import Emit, Game, GameSettings, offer, open_store
from hrtml_core.web.messages import PLAY_KINDS, error
from hrtml_core.web.study import STEP_MARK, Progress, Protocol, Step, participant_seed, progress


class StudyTab:
    def __init__(self, protocol: Protocol, pm: HrtmlPluginManager, *, participant: str, db: str,
                 llm: str, emit: Emit, lock: dict[str, Any]) -> None:
        self.protocol = protocol
        self.pm = pm
        self.participant = participant
        self.db = db
        self.llm = llm
        self.emit = emit
        self.inbox: queue.Queue[Any] = queue.Queue(maxsize=1024)
        self.game: Game | None = None
        self._stop = threading.Event()
        self._lock = lock
        self._guard = lock.setdefault("_guard", threading.Lock())

    def post(self, message: Any) -> bool:
        game = self.game
        if game is not None and message.type in PLAY_KINDS:
            return game.post(message)
        return offer(self.inbox, message)

    def stop(self) -> None:
        self._stop.set()
        if self.game is not None:
            self.game.stop()
        offer(self.inbox, None)

    def run(self) -> None:
        with self._guard:
            if self._lock.get(self.participant):
                self.emit(error(f"participant {self.participant} is already open in another "
                                "tab; close it first"))
                return
            self._lock[self.participant] = True
        store = open_store(self.db)
        try:
            self._steps(store)
        finally:
            store.close()
            with self._guard:
                self._lock[self.participant] = False

    def _steps(self, store: Any) -> None:
        while not self._stop.is_set():
            now = progress(store, self.protocol, self.participant)
            step = now.current
            if step is None:
                self.emit({"type": "finished", "text": self.protocol.finished_text,
                           "participant": self.participant})
                return
            position = {"index": sum(1 for s in now.steps if s.id in now.done),
                        "total": len(now.steps)}
            if step.kind == "trial":
                self.emit({"type": "step", "step": step.public(), **position})
                if self._wait_next() and not self._stop.is_set():
                    self._play(step, store)
            else:
                trial_id = now.trial_of.get(step.trial_step or "")
                self.emit({"type": "step", "step": step.public(), **position,
                           "answers": {q.id: now.answers.get((trial_id, q.id))
                                       for q in step.questions}})
                self._page(step, trial_id, now, store)

    def _wait_next(self) -> bool:
        while not self._stop.is_set():
            message = self.inbox.get()
            if message is None:
                return False
            if message.type == "next":
                return True
            self.emit(error("press Start to begin the game"))
        return False

    def _page(self, step: Step, trial_id: int | None, now: Progress, store: Any) -> None:
        """Store each answer as it comes; `next` completes the page if nothing is missing."""
        questions = {q.id: q for q in step.questions}
        given = {q: now.answers.get((trial_id, q)) for q in questions}
        while not self._stop.is_set():
            message = self.inbox.get()
            if message is None:
                return
            if message.type == "survey":
                question = questions.get(message.question)
                if question is None:
                    self.emit(error(f"no question {message.question!r} on this page"))
                    continue
                try:
                    value = question.check(message.value)
                except ValueError as exc:
                    self.emit(error(str(exc)))
                    continue
                if given.get(question.id) != value:
                    store.add_survey_answer(self.participant, question.id, value,
                                            trial_id=trial_id)
                    given[question.id] = value
                self.emit({"type": "saved", "question": question.id})
            elif message.type == "next":
                missing = [q.id for q in step.questions if q.required and
                           given.get(q.id) in (None, "")]
                if missing:
                    self.emit({"type": "missing", "questions": missing})
                    continue
                store.add_survey_answer(self.participant, STEP_MARK + step.id, "done",
                                        trial_id=trial_id)
                return
            else:
                self.emit(error(f"{message.type!r} is not expected on a questionnaire page"))

    def _play(self, step: Step, store: Any) -> None:
        settings = GameSettings(layout=step.layout or "tutorial", mode=step.mode or "passive",
                                llm=self.llm, seconds=step.seconds,
                                participant=self.participant,
                                seed=participant_seed(self.participant) % 10_000,
                                show_sources=False,  # participants judge the robot unlabelled
                                tags={"study_step": step.id, "study": self.protocol.name})
        self.game = Game(settings, self.emit, self.pm, store=store)
        try:
            self.game.run()
        finally:
            self.game = None
