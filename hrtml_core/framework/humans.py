"""The human side of a session: an input source, a browser's or a simulated one.

A `Session` asks its human source for one action per tick and for the chat
messages typed since the last tick, and tells it what the robot says. The
same protocol serves a person at a browser (`QueueHuman`, fed by the web
server), scripted tests (`ScriptedHuman`) and simulated partners (plugins
registered through `register_human_models`).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.state import KitchenState

if TYPE_CHECKING:
    from hrtml_core.graph.graph import SubtaskGraph
    from hrtml_core.graph.subtask import Subtask
    from hrtml_core.planning.costs import CostTable


@dataclass
class RobotMessage:
    """Something the robot says: a reply, a question, a suggestion or an instruction."""

    tick: int
    kind: str
    text: str
    awaiting: bool = False


@dataclass
class HumanView:
    """What the human (or a model of one) sees on a tick."""

    layout: Layout
    state: KitchenState
    chef: int
    tick: int
    costs: CostTable
    graph: SubtaskGraph | None = None
    suggested: Subtask | None = None
    """The Manager's subtask for the human (a simulated human may only use it when shown)."""
    instruction: str | None = None
    """The instruction shown this tick, if the feedback mode shows one."""
    can_chat: bool = True
    conversation_open: bool = False


@runtime_checkable
class HumanSource(Protocol):
    def act(self, view: HumanView) -> str:
        """One of the six actions for this tick."""

    def take_messages(self, view: HumanView) -> list[str]:
        """Chat messages typed since the last call (answers to a question included)."""

    def hear(self, message: RobotMessage) -> None:
        """The robot said something."""


@dataclass
class ScriptedHuman:
    """A fixed script: actions by tick (then `default`), messages at given ticks.

    `actions` may also be a function of the view, for tests that react.
    """

    actions: list[str] | Callable[[HumanView], str] = field(default_factory=list)
    messages: dict[int, str] = field(default_factory=dict)
    answers: list[str] = field(default_factory=list)
    """Replies to the robot's questions and suggestions, in order."""
    default: str = "stay"
    heard: list[RobotMessage] = field(default_factory=list)

    def act(self, view: HumanView) -> str:
        if callable(self.actions):
            return self.actions(view)
        return self.actions[view.tick] if view.tick < len(self.actions) else self.default

    def take_messages(self, view: HumanView) -> list[str]:
        if view.conversation_open:
            return [self.answers.pop(0)] if self.answers else []
        msg = self.messages.pop(view.tick, None)
        return [msg] if msg else []

    def hear(self, message: RobotMessage) -> None:
        self.heard.append(message)


class QueueHuman:
    """A person at a browser: the web server pushes keys and messages in."""

    def __init__(self) -> None:
        self.keys: deque[str] = deque(maxlen=4)
        self.inbox: deque[str] = deque(maxlen=16)
        self.outbox: deque[RobotMessage] = deque(maxlen=64)

    def push_key(self, action: str) -> None:
        self.keys.append(action)

    def push_message(self, text: str) -> None:
        self.inbox.append(text)

    def act(self, view: HumanView) -> str:
        return self.keys.popleft() if self.keys else "stay"

    def take_messages(self, view: HumanView) -> list[str]:
        out = list(self.inbox)
        self.inbox.clear()
        return out

    def hear(self, message: RobotMessage) -> None:
        self.outbox.append(message)

    def drain(self) -> Iterable[RobotMessage]:
        while self.outbox:
            yield self.outbox.popleft()
