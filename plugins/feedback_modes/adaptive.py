"""The adaptive feedback mode HRT-ML proposed: choose the level from T, C_h and C_l.

HRT-ML's rule, with T the task complexity, C_h the human's capability and
C_l the LLM's (estimates: hrtml_core.framework.capability):

    C_h > T, C_l < T  -> passive to active  (the human leads; the robot asks little)
    C_h < T, C_l > T  -> superactive         (the robot closes the gap)
    C_h < T, C_l < T  -> passive to active  (frequent advice would mislead)
    C_h > T, C_l > T  -> active              (peers, at a comfortable pace)

"Passive to active" is resolved by how far the LLM falls short: active when
C_l is within `margin` of T, passive below that. hrtml adds the paper's other
finding, that talk costs the human effort: when the human stands still after
most robot messages (the session's interruption estimate above
`interruption_limit`), the level steps down one (superactive -> active ->
passive). Hysteresis: a comparison
only flips when an estimate crosses T by more than `margin`; a new target
must hold for `settle_seconds` and the last switch be `dwell_seconds` old.
It starts passive, the least intrusive level the rule allows, and moves
only on evidence. Every switch is returned with the estimates that caused it.
"""

from __future__ import annotations

from hrtml_plugins.feedback_modes.basic import (
    ActiveMode,
    FixedMode,
    PassiveMode,
    SuperactiveMode,
)

from hrtml_core.framework.feedback import ModeSwitch, ModeView


class AdaptiveMode:
    name = "adaptive"

    def __init__(self, every_seconds: float = 20.0, margin: float = 0.05,
                 settle_seconds: float = 4.0, dwell_seconds: float = 10.0,
                 interruption_limit: float = 0.5) -> None:
        self.interruption_limit = interruption_limit
        self._costly = False
        self.every_seconds = every_seconds
        self.margin = margin
        self.settle_seconds = settle_seconds
        self.dwell_seconds = dwell_seconds
        self._modes: dict[str, FixedMode] = {
            m.name: m(every_seconds) for m in (PassiveMode, ActiveMode, SuperactiveMode)}
        self._current: str | None = None
        self._human_above: bool | None = None
        self._llm_above: bool | None = None
        self._candidate: str | None = None
        self._candidate_since = 0
        self._switched_at = 0

    # The fixed modes' answers, for the mode in force.
    def _mode(self) -> FixedMode:
        mode = self._modes[self._current or "passive"]
        mode.every_seconds = self.every_seconds
        return mode

    def current(self) -> str:
        return self._current or "passive"

    def human_can_chat(self) -> bool:
        return True

    def wants_suggestion(self, view: ModeView) -> bool:
        return self._mode().wants_suggestion(view)

    def shows_instruction(self, view: ModeView) -> bool:
        return self._mode().shows_instruction(view)

    # The rule.
    def _above(self, previous: bool | None, value: float, threshold: float) -> bool:
        if previous is None:
            return value > threshold
        if previous:
            return value > threshold - self.margin
        return value > threshold + self.margin

    def target(self, task: float, human: float, llm: float, interruption: float = 0.0) -> str:
        self._human_above = self._above(self._human_above, human, task)
        self._llm_above = self._above(self._llm_above, llm, task)
        if not self._human_above and self._llm_above:
            goal = "superactive"
        elif self._human_above and self._llm_above:
            goal = "active"
        else:
            goal = "active" if llm >= task - self.margin else "passive"
        self._costly = self._above(self._costly, interruption, self.interruption_limit)
        if self._costly:
            goal = {"superactive": "active", "active": "passive"}.get(goal, goal)
        return goal

    def observe(self, view: ModeView) -> ModeSwitch | None:
        stats = view.stats or {}
        if not {"task", "human", "llm"} <= stats.keys():
            return None
        interruption = stats.get("interruption", 0.0)
        goal = self.target(stats["task"], stats["human"], stats["llm"], interruption)
        reason = {"task": stats["task"], "human": stats["human"], "llm": stats["llm"],
                  "interruption": interruption, "tick": view.tick}
        if self._current is None:
            # Start with the least intrusive level of the rule; speak more on evidence.
            self._current = "passive"
            self._switched_at = view.tick
            return ModeSwitch("adaptive", "passive", {**reason, "why": "start"})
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
