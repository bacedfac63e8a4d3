"""One trial: the kitchen, the robot's Coordinator and Manager, a human source, the clock.

The same loop serves a person at a browser and a simulated human, so the
code that is evaluated is the code people play with. Everything that
happens is written to the store tick by tick. Conversations pause the game:
while the robot waits for an answer, the kitchen does not advance (what is
said meanwhile is stored with the next tick).

Clocks: with the virtual clock a tick takes as long as the machine needs;
an answer from a slow backend only takes effect after as many ticks as its
measured latency spans (so slow models are charged honestly). With the wall
clock, ticks are paced at `tick_seconds` for people.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel, Field

from hrtml_core.errors import HrtmlError
from hrtml_core.framework.agent import RobotAgent
from hrtml_core.framework.calls import CallRunner
from hrtml_core.framework.capability import (
    HumanCapability,
    LLMCapability,
    Rate,
    task_complexity,
)
from hrtml_core.framework.coordinator import Coordinator, Reply
from hrtml_core.framework.feedback import ModeView
from hrtml_core.framework.humans import HumanSource, HumanView, RobotMessage
from hrtml_core.framework.manager import Assignment, Manager, StatusChange
from hrtml_core.graph.subtask import Subtask
from hrtml_core.kitchen.actions import ACTIONS
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.layout_files import load_layout
from hrtml_core.kitchen.rules import Kitchen
from hrtml_core.kitchen.state import KitchenState
from hrtml_core.planning.costs import cost_table
from hrtml_core.plugins import HrtmlPluginManager, registry
from hrtml_core.reasoning.caller import CallRecord, CallResult, Reasoner
from hrtml_core.reasoning.requests import RequestKind, Situation
from hrtml_core.reasoning.select import renderer_for, resolve_backend

READING_WINDOW = 3
"""Ticks after a robot message in which standing still is put down to reading it."""

MAX_QUESTION_WAIT = 200
"""Polls of a simulated human for an answer before the question is dropped."""


class SessionConfig(BaseModel):
    """What defines a trial."""

    layout: str = "easy"
    mode: str = "passive"
    backend: str = "rules"
    prompts: str | None = None
    """A registered prompt set or a folder; None: the default set (for backends that read
    prompts)."""
    planner: str = "greedy-dfs"
    human: str = "scripted"
    participant: str | None = None
    seed: int = 0
    seconds: float | None = Field(default=None, gt=0)
    """Trial length; None means the layout's own."""
    virtual_clock: bool = True
    suggest_every: float = Field(default=20.0, gt=0)


@dataclass
class TrialSummary:
    trial_id: int | None
    layout: str
    mode: str
    score: int
    soups: int
    ticks: int
    robot_messages: int
    human_messages: int
    fallbacks: int
    calls: int
    wall_seconds: float
    status: str = "finished"
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Tick:
    """What one tick collects for the store."""

    messages: list[tuple[str, str, str]] = field(default_factory=list)
    assignments: list[tuple[str, Subtask | None, str]] = field(default_factory=list)
    revisions: list[tuple[str, int | None, list[str]]] = field(default_factory=list)
    calls: list[CallRecord] = field(default_factory=list)
    switches: list[Any] = field(default_factory=list)


def _build(kind: str, name: str, pm: HrtmlPluginManager | None, **kwargs: Any) -> Any:
    factory = registry(kind, pm).get(name)
    return factory(**kwargs) if kwargs else factory()


class Session:
    """Runs one trial. `run()` plays it to the end; `tick()` advances one tick."""

    def __init__(self, config: SessionConfig, human: HumanSource, store: Any | None = None,
                 pm: HrtmlPluginManager | None = None, layout: Layout | None = None,
                 backend: Any | None = None, on_tick: Callable[[Session], None] | None = None
                 ) -> None:
        self.config = config
        self.layout = layout or load_layout(config.layout)
        self.kitchen = Kitchen(self.layout)
        self.costs = cost_table(self.layout)
        self.human = human
        self.store = store
        self.on_tick = on_tick
        self.robot = self.layout.robot
        planner = _build("planner", config.planner, pm)
        self.mode = _build("feedback_mode", config.mode, pm)
        if hasattr(self.mode, "every_seconds"):
            self.mode.every_seconds = config.suggest_every
        rules = _build("llm_backend", "rules", pm)
        self.backend = backend or (rules if config.backend == "rules"
                                   else resolve_backend(config.backend, pm))
        self.reasoner = Reasoner(self.backend, fallback=rules,
                                 render=renderer_for(config.prompts, self.backend, pm))
        self.runner = CallRunner(self.reasoner.inline, config.virtual_clock,
                                 self.layout.trial.tick_seconds)
        self._tick = _Tick()
        self.task = task_complexity(self.layout)
        self.human_capability = HumanCapability()
        self.llm_capability = LLMCapability()
        self.mode_ticks: dict[str, int] = {}
        self.interruption = Rate(0.2, weight=8)
        """Share of post-message ticks the human stood still: what the robot's talk costs."""
        self._last_message_tick = -10**6
        self._shown_for: int | None = None
        self.coordinator = Coordinator(self.reasoner, record=self._tick_call,
                                       on_suggestion=self.llm_capability.suggestion)
        self.manager = Manager(self.reasoner, robot=self.robot, record=self._tick_call)
        self.agent = RobotAgent(self.layout, planner, self.robot, seed=config.seed)
        self.seconds = config.seconds or self.layout.trial.seconds
        self.ticks_total = round(self.seconds / self.layout.trial.tick_seconds)
        self.state: KitchenState = self.kitchen.reset()
        self.score = 0
        self.soups = 0
        self.robot_messages = 0
        self.human_messages = 0
        self.fallbacks = 0
        self.calls = 0
        self.conversation_open = False
        self.last_suggestion_tick: int | None = 0
        self.instruction: str | None = None
        self.shown_instruction: str | None = None
        """The instruction on the human's screen (shown by the mode, kept until it is done)."""
        self.suggested: Subtask | None = None
        self.trial_id: int | None = None
        self.changes: list[StatusChange] = []
        self.dialogue: list[RobotMessage] = []
        self._wait_polls = 0
        self._started = time.perf_counter()
        self._next_wall = 0.0
        self._new_human_assignment = False
        self.lateness_ms: list[float] = []
        """Per tick, how late it started against the wall-clock schedule (wall clock only)."""
        ready = getattr(self.backend, "check_ready", None)
        if callable(ready):
            ready()  # a missing key or extra is a clear error before the game starts
        self._start()

    # ------------------------------------------------------------- set-up --
    def _situation(self, **kw: Any) -> Situation:
        order = self.kitchen.scorer.current_order(self.soups)
        return Situation(layout=self.layout, state=self.state, costs=self.costs, order=order,
                         graph=self.coordinator.graph, robot=self.robot,
                         assigned=dict(self.manager.assigned), **kw)

    def _start(self) -> None:
        if self.store is not None:
            from hrtml_core.framework.records import TrialInfo

            self.trial_id = self.store.start_trial(TrialInfo(
                layout=self.layout.name, mode=self.config.mode,
                backend=getattr(self.backend, "name", self.config.backend),
                planner=self.config.planner, human=self.config.human, seed=self.config.seed,
                seconds=self.seconds, ticks_planned=self.ticks_total,
                participant=self.config.participant,
                extra={"tick_seconds": self.layout.trial.tick_seconds,
                       "virtual_clock": self.config.virtual_clock}))
        graph = self.coordinator.start_order(self._situation())
        self._tick.revisions.append(("initial graph", None, [f"{len(graph)} subtasks"]))

    def _tick_call(self, record: CallRecord) -> None:
        self.calls += 1
        self.fallbacks += int(record.fallback)
        self._tick.calls.append(record)
        self.llm_capability.call(record.fallback, record.latency_ms,
                                 self.layout.trial.tick_seconds)

    # -------------------------------------------------------------- views --
    @property
    def done(self) -> bool:
        return self.state.timestep >= self.ticks_total

    def mode_view(self) -> ModeView:
        return ModeView(tick=self.state.timestep, tick_seconds=self.layout.trial.tick_seconds,
                        ticks_total=self.ticks_total,
                        last_suggestion_tick=self.last_suggestion_tick,
                        new_human_assignment=self._new_human_assignment,
                        human_messages=self.human_messages, robot_messages=self.robot_messages,
                        stats={"task": self.task, "human": self.human_capability.value,
                               "llm": self.llm_capability.value,
                               "interruption": round(self.interruption.value, 4)})

    def human_view(self) -> HumanView:
        return HumanView(layout=self.layout, state=self.state, chef=1 - self.robot,
                         tick=self.state.timestep, costs=self.costs,
                         graph=self.coordinator.graph, suggested=self.suggested,
                         instruction=self.shown_instruction,
                         can_chat=self.mode.human_can_chat(),
                         conversation_open=self.conversation_open)

    # ----------------------------------------------------------- dialogue --
    def _say(self, kind: str, text: str, awaiting: bool = False) -> None:
        msg = RobotMessage(tick=self.state.timestep, kind=kind, text=text, awaiting=awaiting)
        self.robot_messages += 1
        self._last_message_tick = self.state.timestep
        self.dialogue.append(msg)
        self._tick.messages.append(("robot", kind, text))
        self.human.hear(msg)

    def _reply(self, reply: Reply) -> None:
        self._say(reply.kind, reply.text, reply.awaiting)
        self.conversation_open = reply.awaiting
        if reply.changes:
            self._tick.revisions.append((reply.kind, reply.query_type, reply.changes))
            self._reassign_after_revision()

    def say(self, text: str) -> Reply | None:
        """A chat message from the human (the browser calls this; sources are polled)."""
        text = text.strip()[:500]
        if not text:
            return None
        self.human_messages += 1
        self._tick.messages.append(("human", "answer" if self.conversation_open else "chat",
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
                               self._reply, self.state.timestep)
            return None
        reply = self.coordinator.on_message(text, situation)
        self._reply(reply)
        return reply

    def dismiss(self) -> None:
        """The human closed the conversation without answering."""
        self.coordinator.dismiss()
        self.conversation_open = False

    def _reassign_after_revision(self) -> None:
        """A changed graph may change what the robot should do: release its current subtask."""
        graph = self.coordinator.graph
        if graph is None:
            return
        if any(s.status.value == "EMERGENCY" and s.assignee is None for s in graph.subtasks) \
                or self.manager.assigned["robot"] not in graph:
            self.manager.release(graph, "robot")
        else:
            sid = self.manager.assigned["robot"]
            if sid is not None and graph.get(sid).preferred == "human":
                self.manager.release(graph, "robot")

    # --------------------------------------------------------------- loop --
    def _poll_human_messages(self) -> None:
        view = self.human_view()
        for text in self.human.take_messages(view):
            self.say(text)

    def tick(self) -> bool:
        """Advance one tick (or wait, while a conversation is open). False when the trial ended."""
        if self.done:
            return False
        self.runner.poll(self.state.timestep)
        self._poll_human_messages()
        if self.conversation_open:
            self._wait_polls += 1
            if self._wait_polls > MAX_QUESTION_WAIT:
                self.dismiss()
            return True
        graph = self.coordinator.graph
        assert graph is not None
        view = self.mode_view()
        switch = self.mode.observe(view)
        if switch is not None:
            self._tick.switches.append(switch)
        if self.mode.wants_suggestion(view) and not self.runner.busy("suggest"):
            self.last_suggestion_tick = self.state.timestep
            situation = self._situation()
            if not self.reasoner.inline:
                situation.graph = graph.copy()
            self.runner.submit("suggest", lambda: self.coordinator.suggest(situation),
                               self._on_suggestion, self.state.timestep)
            if self.conversation_open:
                return True
        self._assign(graph)
        view = self.mode_view()
        if self.manager.assigned["human"] is None or self.suggested is None or \
                self.manager.assigned["human"] != self.suggested.id:
            self.shown_instruction = None  # done, or taken back
        if self.instruction and self.mode.shows_instruction(view) and \
                self.instruction != self.shown_instruction:
            self._say("instruction", self.instruction)
            self.shown_instruction = self.instruction
            self._shown_for = self.suggested.id if self.suggested is not None else None
        self._new_human_assignment = False
        human_action = self.human.act(self.human_view())
        if human_action not in ACTIONS:
            human_action = "stay"
        human_sid = self.manager.assigned["human"]
        human_targets = tuple(graph.get(human_sid).targets) if human_sid in graph else ()
        robot_action = self.agent.act(self.state, graph, self.manager.assigned["robot"],
                                      human_targets)
        joint = (robot_action, human_action) if self.robot == 0 else (human_action, robot_action)
        previous = self.state
        human_task = self.manager.assigned["human"]
        planned = self.manager.planned["human"]
        current_mode = self.mode.current()
        self.mode_ticks[current_mode] = self.mode_ticks.get(current_mode, 0) + 1
        result = self.kitchen.step(self.state, joint)
        self.state = result.state
        self.score += result.reward
        judging = self._situation(previous=previous, events=result.events) \
            if self.manager.use_judge else None
        self.changes = self.manager.observe(graph, result.events, self.state, judging)
        self._rate_human(graph, human_task is not None, human_action, human_task, planned)
        delivered = sum(1 for e in result.events if e.kind.value == "delivered")
        if delivered:
            self.soups = self.state.served
            self._next_order(graph)
        else:
            self._plan_ahead()
        self._record(previous.timestep, robot_action, human_action, result.reward,
                     result.events)
        if self.on_tick is not None:
            self.on_tick(self)
        return not self.done

    def _rate_human(self, graph, had_subtask: bool, action: str, task: int | None,
                    planned: int) -> None:
        """Feed the estimates: the human's capability, and what the robot's talk costs it.

        Standing still just after a robot message is the message's cost (reading),
        not the human's lack of skill, so it counts toward the interruption estimate.
        """
        still = action == "stay"
        after_message = self.state.timestep - 1 - self._last_message_tick <= READING_WINDOW
        if after_message and self.robot_messages:
            self.interruption.add(1.0 if still else 0.0)
        else:
            self.human_capability.tick(had_subtask, still)
        for change in self.changes:
            if change.chef != "human" or change.new != "SUCCESS":
                continue
            if change.subtask == task and change.subtask in graph:
                self.human_capability.finished(planned, graph.get(change.subtask).running_time)
            if self._shown_for is not None:
                self.human_capability.followed(change.subtask == self._shown_for)
                self._shown_for = None

    def _assign(self, graph) -> None:
        if not self.manager.free() or self.runner.busy("assign"):
            return
        situation = self.manager.prepare(graph, self._situation())
        if situation is None:
            return
        if not self.reasoner.inline:
            situation.graph = graph.copy()  # the loop goes on changing the real one
        request = self.reasoner.prepare(RequestKind.ASSIGN, situation)
        self.runner.submit("assign", lambda: self.reasoner.run(request),
                           lambda result: self._on_assignment(result, situation),
                           self.state.timestep)

    def _on_assignment(self, result: CallResult, asked: Situation) -> None:
        graph = self.coordinator.graph
        now = asked if self.reasoner.inline else (
            self.manager.prepare(graph, self._situation()) or self._situation())
        assignment = self.manager.finish(graph, result, now)
        if assignment is not None:
            self._log_assignment(assignment)

    def _on_suggestion(self, reply: Reply | None) -> None:
        if reply is not None:
            self._reply(reply)

    def _plan_ahead(self) -> None:
        """Once this soup cooks, plan the next one (a GENERATE_GRAPH call beside the loop)."""
        if self.runner.busy("lookahead"):
            return
        order = self.kitchen.scorer.current_order(self.soups + 1)
        if not self.coordinator.lookahead_due(order):
            return
        ahead = self.coordinator.lookahead_situation(self._situation(), order)
        request = self.reasoner.prepare(RequestKind.GENERATE_GRAPH, ahead)

        def done(result: CallResult) -> None:
            self._tick_call(result.record)
            if self.coordinator.add_lookahead(result.answer, order):
                self._tick.revisions.append(("next soup planned ahead", None, []))

        self.runner.submit("lookahead", lambda: self.reasoner.run(request), done,
                           self.state.timestep)

    def _log_assignment(self, a: Assignment) -> None:
        if a.robot is not None:
            self._tick.assignments.append(("robot", a.robot, ""))
        if a.human is not None:
            self.suggested = a.human
            self.instruction = a.instruction or None
            self._new_human_assignment = True
            self._tick.assignments.append(("human", a.human, a.instruction))

    def _next_order(self, graph) -> None:
        """A soup was served: the graph moves on to the next order."""
        ahead = bool(graph.soup_nodes(graph.soup + 1))
        new = self.coordinator.finish_soup(self._situation())
        if not ahead:
            self.manager.reset()
            self.suggested = None
            self.instruction = None
            self.shown_instruction = None
        else:
            for role in ("robot", "human"):
                if self.manager.assigned[role] not in new:
                    self.manager.assigned[role] = None
        self._tick.revisions.append(("next order", None, [f"{len(new)} subtasks"]))

    def _record(self, tick: int, robot_action: str, human_action: str, reward: int,
                events) -> None:
        collected, self._tick = self._tick, _Tick()
        if self.store is None or self.trial_id is None:
            return
        from hrtml_core.framework.records import (
            AssignmentRow,
            CallRow,
            EventRow,
            MessageRow,
            ModeSwitchRow,
            RevisionRow,
            TickRecord,
        )

        graph = self.coordinator.graph
        graph_json = graph.to_json() if graph is not None and collected.revisions else None
        record = TickRecord(
            tick=tick, robot_action=robot_action, human_action=human_action, reward=reward,
            score=self.score,
            events=[EventRow.from_event(e) for e in events],
            messages=[MessageRow(sender=s, kind=k, text=t) for s, k, t in collected.messages],
            assignments=[AssignmentRow(chef=c, subtask_id=s.id if s else None,
                                       subtask_name=s.name if s else None,
                                       instruction=i or None)
                         for c, s, i in collected.assignments],
            revisions=[RevisionRow(reason=r, query_type=None if q is None else str(q),
                                   graph=graph_json, changes=ch)
                       for r, q, ch in collected.revisions],
            calls=[CallRow(kind=c.kind, backend=c.backend, latency_ms=c.latency_ms,
                           tokens_in=c.tokens_in, tokens_out=c.tokens_out,
                           outcome="fallback" if c.fallback else c.outcome,
                           fallback=c.fallback, attempts=c.attempts, error=c.error or None,
                           request_json=c.request_json, response_json=c.response_json)
                   for c in collected.calls],
            mode_switches=[ModeSwitchRow(from_mode=s.from_mode, to_mode=s.to_mode,
                                         reason=s.reason) for s in collected.switches],
        )
        self.store.record_tick(self.trial_id, record)

    # ---------------------------------------------------------------- run --
    def run(self) -> TrialSummary:
        """Play the trial to the end (virtual clock: as fast as possible)."""
        tick_s = self.layout.trial.tick_seconds
        self._next_wall = time.perf_counter()
        try:
            while self.tick():
                if not self.config.virtual_clock:
                    self._next_wall += tick_s
                    delay = self._next_wall - time.perf_counter()
                    if delay > 0:
                        time.sleep(delay)
                    # How late this tick starts against the schedule (the loop must not wait).
                    self.lateness_ms.append(max(0.0, time.perf_counter() - self._next_wall)
                                            * 1000)
        except HrtmlError:
            self._finish("aborted")
            raise
        except BaseException:
            self._finish("crashed")
            raise
        return self._finish("finished")

    def _finish(self, status: str) -> TrialSummary:
        self.runner.close()
        self.reasoner.close()
        if self.store is not None and self.trial_id is not None:
            try:
                self.store.finish_trial(self.trial_id, self.score, self.soups, status=status)
            except HrtmlError:
                pass
        return TrialSummary(
            trial_id=self.trial_id, layout=self.layout.name, mode=self.config.mode,
            score=self.score, soups=self.soups, ticks=self.state.timestep,
            robot_messages=self.robot_messages, human_messages=self.human_messages,
            fallbacks=self.fallbacks, calls=self.calls,
            wall_seconds=time.perf_counter() - self._started, status=status,
            extra={"mode_ticks": dict(self.mode_ticks), "task": self.task,
                   "human_capability": self.human_capability.value,
                   "llm_capability": self.llm_capability.value},
        )
