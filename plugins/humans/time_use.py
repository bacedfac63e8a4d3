"""Where a simulated person's ticks go, and what the robot's advice turned out to be.

`hrtml eval` stores these counts with each trial (`trial_metrics`, names `human:KEY`)
so that `bench/mode_effects.py` can show, per layout and mode, *why* one feedback
mode scores above another: reading time, being lost, mistakes, getting in the
robot's way, doing what the robot was doing, waiting for a pot, and how many
instructions and suggestions were right, useless or wrong. Every tick the person
plays is counted in exactly one of `TICK_KINDS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

TICK_KINDS: tuple[str, ...] = (
    "reading", "thinking", "replanning", "pace", "idle", "idle_pot", "wander", "block",
    "wrong_ingredient", "duplicate", "working", "waiting")
"""What one tick of the person was: reading or typing; deciding or searching; re-planning
after an instruction that contradicted their step; between key presses; nothing they
knew to do (`idle_pot`: while a pot cooks); one of the three mistakes; working on a step
the robot was on too (`duplicate`); working on a step of their own; waiting for an answer
to a message that got none (`waiting`, the `unanswered` mechanism)."""

ADVICE_KINDS: tuple[str, ...] = (
    "instructions", "followed", "ignored", "right", "came_to_nothing", "misleading",
    "contradicted", "suggestions", "accepted", "refused", "useless", "help_asked",
    "lost_track", "missed", "decisions", "routine", "unanswered")
"""Counts of advice: instructions heard and their fate (followed or ignored; once followed,
right or came to nothing; `misleading`: naming nothing on the plan; `contradicted`:
naming another step than the one they were on), suggestions heard (accepted, refused,
`useless`: accepted but changing nothing on the plan), requests for help, messages that
made them lose their step (`lost_track`, overload) and instructions or answers so missed;
their own decisions (`decisions`), of which `routine` (a step of their role); and messages
they wanted to send that got no answer (`unanswered`)."""


@dataclass
class TimeUse:
    """Tick and advice counts of one trial (the `human:` metrics)."""

    ticks: dict[str, int] = field(default_factory=lambda: dict.fromkeys(TICK_KINDS, 0))
    advice: dict[str, int] = field(default_factory=lambda: dict.fromkeys(ADVICE_KINDS, 0))
    blocking_robot: int = 0
    """Ticks the robot stood next to them, still (waiting on them, or parked beside them)."""
    blocked_by_robot: int = 0
    """Ticks their legs found the way blocked by the robot, or yielded to it."""

    def tick(self, kind: str) -> None:
        self.ticks[kind] += 1

    def count(self, kind: str) -> None:
        self.advice[kind] += 1

    def figures(self) -> dict[str, int]:
        """Flat counts: `tick_KIND`, the advice counts, `blocking_robot`, `blocked_by_robot`."""
        return {**{f"tick_{k}": v for k, v in self.ticks.items()}, **self.advice,
                "blocking_robot": self.blocking_robot, "blocked_by_robot": self.blocked_by_robot}
