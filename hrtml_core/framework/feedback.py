"""The feedback-mode protocol: when the robot speaks and what the human may say.

A mode answers three questions every tick, from a `ModeView` of the trial:
may the human chat, is it time for a proactive suggestion, and should the
Manager's instruction for the human be shown. Modes are plugins
(`register_feedback_modes`); a session asks `current()` for the name of the
mode in force (adaptive modes change it during a trial).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable


@dataclass
class ModeView:
    """What a mode may look at: the clock and the conversation so far."""

    tick: int
    tick_seconds: float
    ticks_total: int
    last_suggestion_tick: int | None = None
    new_human_assignment: bool = False
    human_messages: int = 0
    robot_messages: int = 0
    stats: dict[str, float] | None = None
    """Estimates for adaptive modes (task complexity, human and LLM capability...)."""


@dataclass
class ModeSwitch:
    """An adaptive mode changing the mode in force, with the reasons."""

    from_mode: str
    to_mode: str
    reason: dict[str, float | str]


@runtime_checkable
class FeedbackMode(Protocol):
    name: str

    def current(self) -> str:
        """The name of the mode in force (itself, except for adaptive modes)."""

    def human_can_chat(self) -> bool:
        """Whether the chat box is open to the human."""

    def wants_suggestion(self, view: ModeView) -> bool:
        """Whether the Coordinator should make a proactive suggestion now."""

    def shows_instruction(self, view: ModeView) -> bool:
        """Whether the Manager's instruction for the human is shown this tick."""

    def observe(self, view: ModeView) -> ModeSwitch | None:
        """See the trial go by; adaptive modes return a switch when they change."""
