"""The adaptive feedback mode: HRT-ML's rule on online estimates, any of the four levels.

With T the task complexity, C_h the human's capability and C_l the LLM's
(estimates: hrtml_core.framework.capability, all observed, none a simulated
human's parameter), HRT-ML proposes:

    C_h > T, C_l < T  -> passive to active  (the human leads; the robot asks little)
    C_h < T, C_l > T  -> superactive         (the robot closes the gap)
    C_h < T, C_l < T  -> passive to active  (frequent advice would mislead)
    C_h > T, C_l > T  -> active              (peers, at a comfortable pace)

hrtml's reading of it (`target`) is what the simulated study (docs/evaluation.md,
tuning seeds 0 and 3-6, 80 participants per cell) supports. Whether talk pays depends
first on whether the robot is right and on time: with the plain `rules` robot
superactive was the best fixed level on every layout, for capable people too (its
instructions save them decisions); with the study's slow, often wrong robot
(`--llm degraded:rules`) only people out of their depth gained from it (hard:
superactive 22.5 against inactive 13.9), while on easy and medium its late and
wrong advice cost more than it gave (inactive best). So:

- C_l above `strong` (and above T): superactive, the robot closes whatever gap there is,
  `strong` 0.62 since the seventh pass (0.72 before): with the refit population (skill
  0.08) superactive was the best fixed level on every layout of the tuning seeds under
  `degraded:rules` too (easy 66.2 against 58.3), and the degraded robot's C_l at its first
  call is 0.69-0.70, so 0.72 left easy and medium at inactive (adaptive −8.0 and −7.3
  against superactive, tuning seeds pooled); at 0.62 it played superactive throughout and
  tied it (docs/evaluation.md, seventh pass);
  on a kitchen above `instruct_above` or for a person out of their depth. The default
  0 instructs on any kitchen: a threshold of 0.3 (inactive for a capable person on easy)
  cost adaptive 2.2 points in each layout under plain `rules` against the rule without it
  (tuning seeds 0, 3, 4 pooled; no effect under `degraded:rules`, docs/evaluation.md);
- C_h below T (out of their depth) and C_l above `failing` (the LLM is weak but not
  clearly failing): superactive;
- new to a demanding kitchen (T above `coach_above`, within the first `coach_seconds`):
  counted as out of their depth; instructions teach the recipe and the places, then
  the robot falls silent for the capable. **Off by default** (`coach_seconds` 0): once
  the sim person weighs instructions and re-plans for them, coaching cost more than it
  taught (degraded, medium, tuning seeds pooled: -1.3 [-6.9, 4.3] against inactive);
- otherwise the human leads: with a strong LLM at `passive` (it answers what they ask;
  reached only with `instruct_above` above 0: with 0.3, under `rules` on easy, tuning
  seeds 0 and 3-6 pooled, with the seventh pass's first refit (skill 0.35), adaptive
  scored 164.3 against superactive's 165.0 and passive's 164.3), else at `quiet`
  (default `inactive`; with that population under `degraded:rules` inactive beat passive
  on easy, while passive beat inactive on medium by 2.0, within noise; `passive` may be
  set);
- talk that costs this person much (the interruption estimate above
  `interruption_limit`: they stand still after most messages) steps the level
  down one (superactive -> active -> passive).

Passive and active were never the best fixed level over the tuning seeds, so the rule
does not choose them except by that step down. C_h enters only through C_h < T: within
a trial (0.35-0.56 at 10 s) it did not tell apart the people whom advice helped from
those it cost.

Decisions are per participant and per trial: it starts at `start` (`auto`: the
level the rule gives once the first reasoning call is on record, from T, the priors
and that call: a slow or an instant LLM is visible at once) and decides
after `warmup_seconds` of evidence; afterwards a comparison only flips when an
estimate crosses its threshold by more than `margin`, and a new level must hold
for `settle_seconds`, the last switch being `dwell_seconds` old. Every switch
is returned with the estimates that caused it.
"""

from __future__ import annotations

import math

from hrtml_plugins.feedback_modes.basic import (
    ActiveMode,
    FixedMode,
    InactiveMode,
    PassiveMode,
    SuperactiveMode,
)

from hrtml_core.framework.feedback import ModeSwitch, ModeView

LEVELS = ("inactive", "passive", "active", "superactive")
STRONG = 0.62
"""C_l above this (and above T) is an LLM whose instructions pay for anyone."""
INSTRUCT_ABOVE = 0.0
"""A strong LLM instructs a capable person only on a kitchen above this complexity."""
QUIET = "inactive"
"""The level when the rule gives no instructions: the human leads (see the module)."""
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
                 interruption_limit: float = 0.9, strong: float = STRONG,
                 failing: float = 0.5, coach_seconds: float = 0.0,
                 coach_above: float = 0.3, instruct_above: float = INSTRUCT_ABOVE,
                 start: str = AUTO, quiet: str = QUIET) -> None:
        if start not in (*LEVELS, AUTO):
            raise ValueError(f"start must be one of {(*LEVELS, AUTO)}, not {start!r}")
        if quiet not in ("inactive", "passive"):
            raise ValueError(f"quiet must be 'inactive' or 'passive', not {quiet!r}")
        self.quiet = quiet
        self.every_seconds = every_seconds
        self.margin = margin
        self.strong = strong
        self.failing = failing
        self.coach_seconds = coach_seconds
        self.coach_above = coach_above
        self.instruct_above = instruct_above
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
        self._llm_works: bool | None = None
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
    def target(self, task: float, human: float, llm: float, interruption: float = 0.0,
               seconds: float = math.inf) -> str:
        """The level for these estimates (keeps the hysteresis state between calls)."""
        m = self.margin
        self._human_above = _above(self._human_above, human, task, m)
        self._strong = _above(self._strong, llm, max(task, self.strong), m)
        self._llm_works = _above(self._llm_works, llm, self.failing, m)
        new_here = seconds < self.coach_seconds and task > self.coach_above
        out_of_depth = not self._human_above or new_here
        # A strong LLM instructs on a kitchen above instruct_above (by default any), or
        # for a person out of their depth.
        strong = self._strong and (task > self.instruct_above or not self._human_above)
        superactive = strong or (out_of_depth and self._llm_works)
        self._costly = _above(self._costly, interruption, self.interruption_limit, m)
        # No instructions: a strong LLM still answers what the human asks (passive); a weak
        # one's answers cost more than they give, so the quiet level is `quiet`.
        goal = "superactive" if superactive else "passive" if self._strong else self.quiet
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
            if stats.get("calls", 1.0) < 1:  # the start waits for the first call's record
                return None
            self._current = self.start if self.start != AUTO else self.target(
                stats["task"], stats["human"], stats["llm"], interruption,
                view.tick * view.tick_seconds)
            self._switched_at = -10**6  # the start is no switch: the first may come early
            return ModeSwitch("adaptive", self._current, {**reason, "why": "start"})
        if view.tick * view.tick_seconds < self.warmup_seconds:
            return None
        goal = self.target(stats["task"], stats["human"], stats["llm"], interruption,
                           view.tick * view.tick_seconds)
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
