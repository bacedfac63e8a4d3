"""Estimates for adaptive feedback: task complexity T, human capability C_h, LLM capability C_l.

HRT-ML proposes choosing the feedback level from how T compares with C_h
and C_l, but leaves the estimates open. hrtml's, all on a 0..1 scale and all
from what the robot can observe (never a simulated human's parameters):

- T, from the layout alone: 0.6 x (1 - teaming fluency) + 0.25 if a recipe
  mixes ingredients + 0.15 x the variety of orders (distinct recipes - 1,
  at most 3, over 3). Corridors and dead ends, mixed soups and several
  orders make a kitchen harder to share (easy 0.21, medium 0.33, hard 0.73).
- C_h, online from the human's record: 0.4 x efficiency (the planner's
  optimal cost over the ticks the human took, per finished subtask) +
  0.4 x activity (1 - the share of ticks it stood still while it had a
  subtask, outside the ticks just after a robot message) + 0.2 x output (its
  finished subtasks per minute, 6 or more counting as 1).
- C_l, online from the backend's record in this session: 0.35 x validity
  (calls that needed no fallback, a refused first answer counting half) +
  0.15 x speed (1 when a call fits in a tick, falling to 0 at ten ticks) +
  0.2 x acceptance (suggestions the human accepted) + 0.3 x advice (shown
  instructions the human carried out).

Each rate starts from a prior worth a few observations, so one early event
does not swing the mode. `interruption` is the share of the ticks just after
a robot message on which the human stood still: what talking costs this person;
`calls`, the reasoning calls on record (an adaptive mode starts once there is one: until
then C_l is only its prior).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hrtml_core.kitchen.fluency import fluency
from hrtml_core.kitchen.layout import Layout


def task_complexity(layout: Layout) -> float:
    mixed = any(len(set(o.ingredients)) > 1 for o in layout.orders)
    variety = min(3, len({o.recipe for o in layout.orders}) - 1) / 3
    return round(0.6 * (1 - fluency(layout)) + 0.25 * mixed + 0.15 * variety, 4)


@dataclass
class Rate:
    """A running mean with a prior worth `weight` observations."""

    prior: float
    weight: float = 3.0
    total: float = 0.0
    count: int = 0

    def add(self, value: float) -> None:
        self.total += value
        self.count += 1

    @property
    def value(self) -> float:
        return (self.prior * self.weight + self.total) / (self.weight + self.count)


OUTPUT_FULL = 6.0
"""Finished subtasks per minute that count as full output."""


@dataclass
class HumanCapability:
    efficiency: Rate = field(default_factory=lambda: Rate(0.5))
    active: Rate = field(default_factory=lambda: Rate(0.5, weight=20))
    compliance: Rate = field(default_factory=lambda: Rate(0.6))
    done: int = 0
    ticks: int = 0
    tick_seconds: float = 0.25

    def finished(self, planned: int, took: int) -> None:
        self.efficiency.add(min(1.0, (planned + 1) / (took + 1)))

    def tick(self, had_subtask: bool, stood_still: bool) -> None:
        self.ticks += 1
        if had_subtask:
            self.active.add(0.0 if stood_still else 1.0)

    def followed(self, yes: bool) -> None:
        self.compliance.add(1.0 if yes else 0.0)

    @property
    def output(self) -> float:
        """Finished subtasks per minute over OUTPUT_FULL, with a prior of half a minute at 3."""
        minutes = self.ticks * self.tick_seconds / 60
        return min(1.0, (self.done + 1.5) / (minutes + 0.5) / OUTPUT_FULL)

    @property
    def value(self) -> float:
        return round(0.4 * self.efficiency.value + 0.4 * self.active.value
                     + 0.2 * self.output, 4)


@dataclass
class LLMCapability:
    validity: Rate = field(default_factory=lambda: Rate(0.8))
    speed: Rate = field(default_factory=lambda: Rate(0.8))
    acceptance: Rate = field(default_factory=lambda: Rate(0.6))
    advice: Rate = field(default_factory=lambda: Rate(0.6))

    def call(self, fallback: bool, latency_ms: float, tick_seconds: float,
             attempts: int = 1) -> None:
        self.validity.add(0.0 if fallback else (1.0 if attempts <= 1 else 0.5))
        ticks = latency_ms / 1000 / tick_seconds
        self.speed.add(max(0.0, min(1.0, 1 - (ticks - 1) / 9)))

    def suggestion(self, accepted: bool) -> None:
        self.acceptance.add(1.0 if accepted else 0.0)

    def advised(self, carried_out: bool) -> None:
        self.advice.add(1.0 if carried_out else 0.0)

    @property
    def value(self) -> float:
        return round(0.35 * self.validity.value + 0.15 * self.speed.value
                     + 0.2 * self.acceptance.value + 0.3 * self.advice.value, 4)


READING_WINDOW = 3
"""Ticks after a robot message in which standing still is put down to reading it."""


@dataclass
class Estimates:
    """The estimates a session keeps for its mode: T, C_h, C_l and what talk costs.

    Standing still just after a robot message is the message's cost (reading),
    not the human's lack of skill, so it counts toward `interruption` instead.
    """

    task: float
    human: HumanCapability = field(default_factory=HumanCapability)
    llm: LLMCapability = field(default_factory=LLMCapability)
    interruption: Rate = field(default_factory=lambda: Rate(0.3, weight=8))
    """Share of post-message ticks the human stood still."""
    _last_message_tick: int = -10**6
    _robot_spoke: bool = False

    @classmethod
    def for_layout(cls, layout: Layout) -> Estimates:
        return cls(task=task_complexity(layout),
                   human=HumanCapability(tick_seconds=layout.trial.tick_seconds))

    def robot_spoke(self, tick: int) -> None:
        self._last_message_tick = tick
        self._robot_spoke = True

    def called(self, record: Any, tick_seconds: float) -> None:
        """A reasoning call's record (a `CallRecord`): fallback, attempts, latency."""
        self.llm.call(record.fallback, record.latency_ms, tick_seconds,
                      getattr(record, "attempts", 1))

    def human_ticked(self, tick: int, graph, changes, action: str, task: int | None,
                     planned: int, shown_for: int | None) -> bool:
        """Learn from the tick that ended at `tick`; True when the shown instruction's
        subtask (`shown_for`) was settled by a subtask the human finished."""
        still = action == "stay"
        if tick - 1 - self._last_message_tick <= READING_WINDOW and self._robot_spoke:
            self.interruption.add(1.0 if still else 0.0)
            self.human.ticks += 1
        else:
            self.human.tick(task is not None, still)
        settled = False
        for change in changes:
            if change.chef != "human" or change.new != "SUCCESS":
                continue
            self.human.done += 1
            if change.subtask == task and change.subtask in graph:
                self.human.finished(planned, graph.get(change.subtask).running_time)
            if shown_for is not None and not settled:
                self.human.followed(change.subtask == shown_for)
                self.llm.advised(change.subtask == shown_for)
                settled = True
        return settled

    def stats(self) -> dict[str, float]:
        return {"task": self.task, "human": self.human.value, "llm": self.llm.value,
                "interruption": round(self.interruption.value, 4),
                "compliance": round(self.human.compliance.value, 4),
                "calls": float(self.llm.validity.count),
                "seconds": round(self.human.ticks * self.human.tick_seconds, 2)}

    def summary(self) -> dict[str, float]:
        return {"task": self.task, "human_capability": self.human.value,
                "llm_capability": self.llm.value}
