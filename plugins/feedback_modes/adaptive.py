"""The adaptive feedback mode: HRT-ML's rule on online estimates, any of the four levels.

With T the task complexity, C_h the human's capability and C_l the LLM's
(estimates: hrtml_core.framework.capability, all observed, none a simulated
human's parameter), HRT-ML proposes:

    C_h > T, C_l < T  -> passive to active  (the human leads; the robot asks little)
    C_h < T, C_l > T  -> superactive         (the robot closes the gap)
    C_h < T, C_l < T  -> passive to active  (frequent advice would mislead)
    C_h > T, C_l > T  -> active              (peers, at a comfortable pace)

hrtml's reading of it (`target`) is what the simulated study (docs/evaluation.md)
supports. Whether talk pays depends first on whether the robot is right: with a
robot whose reasoning is slow and often wrong (`--llm degraded:rules`, the study's
condition) every level that talks lost to inactive on every layout, even for people
out of their depth (C_h < T), because late and wrong instructions and suggestions
cost them more than their own mistakes; with a robot that is right and on time
(plain `rules`) superactive was best on every layout, for capable people too, since
its instructions save them decisions. So:

- C_l above `strong` (and above T): superactive, the robot closes whatever gap there is;
- otherwise inactive: the human leads, and the robot works without words;
- talk that costs this person much (the interruption estimate above
  `interruption_limit`: they stand still after most messages) steps the level
  down one (superactive -> active -> passive).

C_h is still estimated and reported with every switch (`reason`), and T enters as
the floor of `strong`, but neither moves the level by itself: in the simulation the
person's capability estimate within a trial (0.3-0.6 at 10 s) did not tell apart the
people whom advice helped from those it cost (docs/evaluation.md).

Decisions are per participant and per trial: it starts at `start` (`auto`: the
level the rule gives on the first tick, from T, the priors and the first calls:
a slow LLM is visible at once) and decides
after `warmup_seconds` of evidence; afterwards a comparison only flips when an
estimate crosses its threshold by more than `margin`, and a new level must hold
for `settle_seconds`, the last switch being `dwell_seconds` old. Every switch
is returned with the estimates that caused it.
"""

from __future__ import annotations

from hrtml_plugins.feedback_modes.basic import (
    ActiveMode,
    FixedMode,
    InactiveMode,
    PassiveMode,
    SuperactiveMode,
)

from hrtml_core.framework.feedback import ModeSwitch, ModeView

LEVELS = ("inactive", "passive", "active", "superactive")
AUTO = "auto"
"""Start at the level the rule gives for the first estimates (T, the priors, first calls)."""


def _above(previous: bool | None, value: float, threshold: float, margin: float) -> bool:
    """value > threshold, with hysteresis once a side is known."""
    if previous is None:
        return value > threshold
    return value > threshold - margin if previous else value > threshold + margin


class AdaptiveMode:
    name = "adaptive"

    def __init__(self, every_seconds: float = 20.0, margin: float = 0.03,
                 settle_seconds: float = 2.0,
                 dwell_seconds: float = 10.0, warmup_seconds: float = 6.0,
                 interruption_limit: float = 0.9, strong: float = 0.73,
                 start: str = AUTO) -> None:
        if start not in (*LEVELS, AUTO):
            raise ValueError(f"start must be one of {(*LEVELS, AUTO)}, not {start!r}")
        self.every_seconds = every_seconds
        self.margin = margin
        self.strong = strong
        self.settle_seconds = settle_seconds
        self.dwell_seconds = dwell_seconds
        self.warmup_seconds = warmup_seconds
        self.interruption_limit = interruption_limit
        self.start = start
        self._modes: dict[str, FixedMode] = {m.name: m(every_seconds) for m in (
            InactiveMode, PassiveMode, ActiveMode, SuperactiveMode)}
        self._current: str | None = None
        self._human_above: bool | None = None
        self._strong: bool | None = None
        self._costly: bool | None = None
        self._candidate: str | None = None
        self._candidate_since = 0
        self._switched_at = 0

    def _mode(self) -> FixedMode:
        mode = self._modes[self.current()]
        mode.every_seconds = self.every_seconds
        return mode

    def current(self) -> str:
        return self._current or (self.start if self.start != AUTO else "inactive")

    def human_can_chat(self) -> bool:
        return self._mode().human_can_chat()

    def wants_suggestion(self, view: ModeView) -> bool:
        return self._mode().wants_suggestion(view)

    def shows_instruction(self, view: ModeView) -> bool:
        return self._mode().shows_instruction(view)

    # The rule.
    def target(self, task: float, human: float, llm: float, interruption: float = 0.0) -> str:
        """The level for these estimates (keeps the hysteresis state between calls)."""
        m = self.margin
        self._human_above = _above(self._human_above, human, task, m)
        self._strong = _above(self._strong, llm, max(task, self.strong), m)
        self._costly = _above(self._costly, interruption, self.interruption_limit, m)
        goal = "superactive" if self._strong else "inactive"
        if self._costly:
            goal = {"superactive": "active", "active": "passive"}.get(goal, goal)
        return goal

    def observe(self, view: ModeView) -> ModeSwitch | None:
        stats = view.stats or {}
        if not {"task", "human", "llm"} <= stats.keys():
            return None
        interruption = stats.get("interruption", 0.0)
        reason: dict[str, float | str] = {
            "task": stats["task"], "human": stats["human"], "llm": stats["llm"],
            "interruption": interruption, "tick": view.tick}
        if self._current is None:
            self._current = self.start if self.start != AUTO else self.target(
                stats["task"], stats["human"], stats["llm"], interruption)
            self._switched_at = -10**6  # the start is no switch: the first may come early
            return ModeSwitch("adaptive", self._current, {**reason, "why": "start"})
        if view.tick * view.tick_seconds < self.warmup_seconds:
            return None
        goal = self.target(stats["task"], stats["human"], stats["llm"], interruption)
        if goal == self._current:
            self._candidate = None
            return None
        if goal != self._candidate:
            self._candidate, self._candidate_since = goal, view.tick
            return None
        held = (view.tick - self._candidate_since) * view.tick_seconds
        dwelt = (view.tick - self._switched_at) * view.tick_seconds
        if held < self.settle_seconds or dwelt < self.dwell_seconds:
            return None
        old, self._current = self._current, goal
        self._switched_at = view.tick
        self._candidate = None
        return ModeSwitch(old, goal, reason)
