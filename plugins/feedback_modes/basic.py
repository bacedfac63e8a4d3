"""HRT-ML's four fixed feedback levels.

inactive: no language at all, the Manager alone drives the robot.
passive: the robot speaks only when spoken to; the human leads.
active: as passive, plus a proactive suggestion every `every_seconds` of game time.
superactive: as active, plus the Manager's instruction with every assignment.
"""

from __future__ import annotations

from hrtml_core.framework.feedback import ModeSwitch, ModeView


class FixedMode:
    """A mode that never changes; subclasses set the three switches."""

    name = "fixed"
    chat = True
    suggest = False
    instruct = False

    def __init__(self, every_seconds: float = 20.0) -> None:
        self.every_seconds = every_seconds

    def current(self) -> str:
        return self.name

    def human_can_chat(self) -> bool:
        return self.chat

    def wants_suggestion(self, view: ModeView) -> bool:
        if not self.suggest:
            return False
        since = view.tick - (view.last_suggestion_tick or 0)
        return since * view.tick_seconds >= self.every_seconds

    def shows_instruction(self, view: ModeView) -> bool:
        return self.instruct and view.new_human_assignment

    def observe(self, view: ModeView) -> ModeSwitch | None:
        return None


class InactiveMode(FixedMode):
    name = "inactive"
    chat = False


class PassiveMode(FixedMode):
    name = "passive"


class ActiveMode(FixedMode):
    name = "active"
    suggest = True


class SuperactiveMode(FixedMode):
    name = "superactive"
    suggest = True
    instruct = True
