"""The Session's conversation with the human: what each says, and the pause it causes.

A mixin of `Session` (it uses the session's human, mode, Coordinator, Manager, call
runner and tick log): kept apart so the tick's phases read on their own. As in HRT-ML,
a conversation pauses the game; a question from the robot waits for an answer (a
simulated human only `MAX_QUESTION_WAIT` polls long).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hrtml_core.framework.coordinator import Reply
from hrtml_core.framework.humans import RobotMessage
from hrtml_core.graph.subtask import Status
from hrtml_core.reasoning.caller import who_answered
from hrtml_core.reasoning.requests import RequestKind
from hrtml_core.text import clean_message

if TYPE_CHECKING:
    from hrtml_core.framework.session import Session

MAX_QUESTION_WAIT = 200
"""Polls of a simulated human for an answer before the question is dropped."""

MAX_MESSAGE_CHARS = 500


class Dialogue:
    """Chat in both directions; mixed into `Session`."""

    def _say(self: Session, kind: str, text: str, awaiting: bool = False,
             answered_by: str = "") -> None:
        msg = RobotMessage(tick=self.state.timestep, kind=kind, text=text, awaiting=awaiting,
                           answered_by=answered_by)
        self.robot_messages += 1
        self.estimates.robot_spoke(self.state.timestep)
        self.dialogue.append(msg)
        self._log.messages.append(("robot", kind, text))
        self.human.hear(msg)

    def _reply(self: Session, reply: Reply | None) -> None:
        if reply is None:
            return
        self._say(reply.kind, reply.text, reply.awaiting, who_answered(reply.calls))
        self.conversation_open = reply.awaiting
        if reply.changes:
            self._log.revisions.append((reply.kind, reply.query_type, reply.changes))
            self._reassign_after_revision()

    def say(self: Session, text: str) -> Reply | None:
        """A chat message from the human (the browser calls this; sources are polled).

        The text is cleaned first (`hrtml_core.text.clean_message`: any front end's
        surrogates, escapes and control characters); an empty message is ignored (None).
        """
        text = clean_message(text)[:MAX_MESSAGE_CHARS]
        if not text:
            return None
        self.human_messages += 1
        self._log.messages.append(("human", "answer" if self.conversation_open else "chat",
                                   text))
        if not self.mode.human_can_chat():
            self._say("reply", "(The robot does not talk in this mode.)")
            return None
        self._wait_polls = 0
        situation = self._situation()
        if not self.reasoner.inline and not self.config.virtual_clock:
            # The game pauses while the robot thinks; the reply comes on a later tick.
            self.conversation_open = True
            self.runner.submit("chat", lambda: self.coordinator.on_message(text, situation),
                               self._reply, self.state.timestep, kind=RequestKind.CLASSIFY.value)
            return None
        reply = self.coordinator.on_message(text, situation)
        self._reply(reply)
        return reply

    def dismiss(self: Session) -> None:
        """The human closed the conversation without answering."""
        self.coordinator.dismiss()
        self.conversation_open = False

    def _reassign_after_revision(self: Session) -> None:
        """A changed graph may change what the robot should do: release its current subtask."""
        graph = self.coordinator.graph
        if graph is None:
            return
        sid = self.manager.assigned_to("robot")
        if any(s.status == Status.EMERGENCY and s.assignee is None for s in graph.subtasks) \
                or sid not in graph or (sid is not None and graph.get(sid).preferred == "human"):
            self.manager.release(graph, "robot")

    def _take_human_messages(self: Session) -> None:
        for text in self.human.take_messages(self.human_view()):
            self.say(text)

    def _paused_for_answer(self: Session) -> bool:
        """While a conversation is open the kitchen waits (a simulated human only so long)."""
        if not self.conversation_open:
            return False
        self._wait_polls += 1
        if self._wait_polls > MAX_QUESTION_WAIT:
            self.dismiss()
        return True
