"""One trial: the kitchen, the robot's Coordinator and Manager, a human source, the clock.

The same loop serves a person at a browser and a simulated human, so the
code that is evaluated is the code people play with. `tick()` reads as the
phases of one tick, in the style of Overcooked-AI's state transition: poll
finished calls; take the human's messages; pause while the robot waits for
an answer; let the mode speak; assign free chefs; show the instruction; get
both actions; step the kitchen; observe the events; hand the tick's log to
the sink. Conversations pause the game: while the robot waits for an answer,
the kitchen does not advance (what is said meanwhile goes with the next tick).

Building a Session reads its layout (unless given one) and plugins, nothing
more: `start()` checks the backend, opens the trial in the sink and asks for
the first graph. A Session runs without a sink (nothing is written).

Clocks: with the virtual clock a tick takes as long as the machine needs; an
answer from a slow backend only takes effect after as many ticks as its
measured latency spans. With the wall clock, ticks are paced at
`tick_seconds` for people, and calls run beside the loop.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.framework.agent import RobotAgent
from hrtml_core.framework.ahead import AskAhead
from hrtml_core.framework.calls import CallRunner
from hrtml_core.framework.capability import Estimates
from hrtml_core.framework.coordinator import Coordinator
from hrtml_core.framework.dialogue import Dialogue
from hrtml_core.framework.feedback import ModeView
from hrtml_core.framework.humans import HumanSource, HumanView, RobotMessage
from hrtml_core.framework.manager import Assignment, Manager, StatusChange
from hrtml_core.framework.records import TrialInfo
from hrtml_core.framework.sink import TrialSink
from hrtml_core.framework.trial import SessionConfig, TrialSummary
from hrtml_core.framework.trial_log import TickLog
from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.subtask import Subtask
from hrtml_core.kitchen.actions import ACTIONS
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.layout_files import load_layout
from hrtml_core.kitchen.rules import Kitchen, StepResult
from hrtml_core.kitchen.seats import Seats
from hrtml_core.kitchen.state import EventKind, KitchenState
from hrtml_core.planning.costs import cost_table
from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.reasoning.backend import ReasoningBackend
from hrtml_core.reasoning.caller import CallRecord, CallResult, Reasoner, who_answered
from hrtml_core.reasoning.requests import RequestKind, Situation
from hrtml_core.reasoning.select import renderer_for, resolve_backend

log = logging.getLogger(__name__)



class Session(Dialogue):
    """Runs one trial. `run()` plays it to the end; `tick()` advances one tick."""

    def __init__(self, config: SessionConfig, human: HumanSource, *, pm: HrtmlPluginManager,
                 sink: TrialSink | None = None, layout: Layout | None = None,
                 backend: ReasoningBackend | None = None,
                 on_tick: Callable[[Session], None] | None = None) -> None:
        self.config = config
        self.layout = layout or load_layout(config.layout)
        self.seats = Seats(self.layout.robot)
        self.kitchen = Kitchen(self.layout)
        self.costs = cost_table(self.layout)
        self.human = human
        self.sink = sink
        self.on_tick = on_tick
        self.seconds = config.seconds or self.layout.trial.seconds
        self.ticks_total = round(self.seconds / self.layout.trial.tick_seconds)
        planner = pm.registry("planner").get(config.planner)()
        self.mode = pm.registry("feedback_mode").get(config.mode)(
            every_seconds=config.suggest_every)
        rules = pm.registry("llm_backend").get("rules")()
        self.backend = backend or (rules if config.backend == "rules"
                                   else resolve_backend(config.backend, pm))
        self.reasoner = Reasoner(self.backend, fallback=rules,
                                 render=renderer_for(config.prompts, self.backend, pm))
        self.runner = CallRunner(self.reasoner, config.virtual_clock,
                                 self.layout.trial.tick_seconds)
        self.estimates = Estimates.for_layout(self.layout)
        self.coordinator = Coordinator(self.reasoner, record=self._note_call,
                                       on_suggestion=self.estimates.llm.suggestion)
        self.manager = Manager(self.reasoner, robot=self.seats.robot, record=self._note_call,
                               use_judge=config.judge)
        self.agent = RobotAgent(self.layout, planner, self.seats.robot, seed=config.seed)
        self.ahead = AskAhead(config.ask_ahead and not self.reasoner.inline,
                              self.layout.trial.tick_seconds)
        """The robot's next assignment asked while it works (slow backends only)."""
        self._assign_for: tuple[str, ...] = ()
        """The chefs the ASSIGN call on its way was asked for."""
        self.state: KitchenState = self.kitchen.reset()
        self.score = self.soups = 0
        self.robot_messages = self.human_messages = 0
        self.fallbacks = self.calls = 0
        self.mode_ticks: dict[str, int] = {}
        self.conversation_open = False
        self.last_suggestion_tick: int | None = 0
        self.instruction: str | None = None
        """The Manager's wording for the human's current subtask (shown only if the mode does)."""
        self.shown_instruction: str | None = None
        """The instruction on the human's screen (shown by the mode, kept until it is done)."""
        self.suggested: Subtask | None = None
        """The Manager's pick for the human: private unless the mode shows the instruction."""
        self.trial_id: int | None = None
        self.changes: list[StatusChange] = []
        self.dialogue: list[RobotMessage] = []
        self.lateness_ms: list[float] = []
        """Per tick, how late it started against the wall-clock schedule (wall clock only)."""
        self.started = False
        self._log = TickLog()
        self._shown_for: int | None = None
        self._new_human_assignment = False
        self._wait_polls = 0
        self._started_at = time.perf_counter()
        self._calls_closed = False
        """Set once the trial's calls are accounted for (`_close_calls`)."""
        self._instruction_by = ""
        """Who answered the assignment behind the current instruction."""

    # ------------------------------------------------------------- set-up --
    def start(self) -> None:
        """Check the backend, open the trial in the sink, warm the backend for this
        kitchen's prompts (`Reasoner.warm`) and ask for the first graph."""
        if self.started:
            return
        self.started = True
        self.backend.check_ready()  # a missing key or extra is a clear error before play
        if self.sink is not None:
            self.trial_id = self.sink.start_trial(TrialInfo(
                layout=self.layout.name, mode=self.config.mode,
                backend=self.backend.name, planner=self.config.planner,
                human=self.config.human, seed=self.config.seed, seconds=self.seconds,
                ticks_planned=self.ticks_total, participant=self.config.participant,
                extra={"tick_seconds": self.layout.trial.tick_seconds,
                       "virtual_clock": self.config.virtual_clock}))
        self.reasoner.warm(self._situation())  # the prompts' fixed parts, before play
        graph = self.coordinator.start_order(self._situation())
        self._log.revisions.append(("initial graph", None, [f"{len(graph)} subtasks"]))
        if not self.reasoner.inline:
            self._first_assignment(graph)

    def _first_assignment(self, graph: SubtaskGraph) -> None:
        """Both chefs' first subtasks, asked before the clock starts, as the first graph
        is: asked on tick 0, a slow backend's answer would idle both chefs for as long
        as it takes. (An inline backend answers on tick 0 at no cost, as before.)"""
        situation = self.manager.prepare(graph, self._situation())
        if situation is None:
            return
        result = self.reasoner.call(RequestKind.ASSIGN, situation)
        assignment = self.manager.finish(graph, result, situation)
        if assignment is not None:
            self._note_assignment(assignment)

    def _situation(self, **kw: Any) -> Situation:
        order = self.kitchen.scorer.current_order(self.soups)
        return Situation(layout=self.layout, state=self.state, costs=self.costs, order=order,
                         graph=self.coordinator.graph, robot=self.seats.robot,
                         assigned=self.manager.assignments(), ticks_total=self.ticks_total,
                         **kw)

    def _snapshot(self, situation: Situation) -> Situation:
        """A situation a call beside the loop may keep: its own copy of the graph."""
        if self.reasoner.inline or situation.graph is None:
            return situation
        return replace(situation, graph=situation.graph.copy())

    def _note_call(self, record: CallRecord) -> None:
        if self._calls_closed:  # a call beside the loop ending after the trial: already
            log.debug("%s answered after the trial ended: recorded as cancelled", record.kind)
            return  # recorded, as cancelled, by `_close_calls`
        self.calls += 1
        self.fallbacks += int(record.fallback)
        self._log.calls.append(record)
        self.estimates.called(record, self.layout.trial.tick_seconds)
        self.ahead.observe(record)

    # -------------------------------------------------------------- views --
    @property
    def done(self) -> bool:
        return self.state.timestep >= self.ticks_total

    @property
    def graph(self) -> SubtaskGraph | None:
        return self.coordinator.graph

    def mode_view(self) -> ModeView:
        return ModeView(tick=self.state.timestep, tick_seconds=self.layout.trial.tick_seconds,
                        ticks_total=self.ticks_total,
                        last_suggestion_tick=self.last_suggestion_tick,
                        new_human_assignment=self._new_human_assignment,
                        human_messages=self.human_messages, robot_messages=self.robot_messages,
                        stats=self.estimates.stats())

    def human_view(self) -> HumanView:
        """What the human's screen shows: the kitchen, the plan, the instruction as text
        (never the Manager's pick itself, nor the mode)."""
        return HumanView(layout=self.layout, state=self.state, chef=self.seats.human,
                         tick=self.state.timestep, costs=self.costs,
                         graph=self.coordinator.graph,
                         instruction=self.shown_instruction,
                         can_chat=self.mode.human_can_chat(),
                         conversation_open=self.conversation_open)

    # -------------------------------------------------------------- phases --
    def tick(self) -> bool:
        """Advance one tick (or wait, while a conversation is open). False when the trial ended."""
        self.start()
        if self.done:
            return False
        self.runner.poll(self.state.timestep)
        self._take_human_messages()
        if self._paused_for_answer():
            return True
        graph = self.coordinator.graph
        assert graph is not None
        if self._let_mode_speak():
            return True
        self._assign_free_chefs(graph)
        self.ahead.tick("robot" in self.manager.free(), self._asking_for_robot(),
                        self.manager.assigned_to("human"))
        self._show_instruction()
        human_task = self.manager.assigned_to("human")
        planned = self.manager.planned_cost("human")
        actions = self._get_actions(graph)
        previous, result = self._step_kitchen(actions)
        self._observe(graph, previous, result, actions["human"], human_task, planned)
        self._hand_log_to_sink(previous.timestep, actions, result)
        if self.on_tick is not None:
            self.on_tick(self)
        return not self.done

    def wait(self) -> None:
        """A tick of the clock while the game is paused (a person's chat box is open):
        the kitchen does not move; answers that arrive meanwhile are applied."""
        self.start()
        self.runner.poll(self.state.timestep)

    def _let_mode_speak(self) -> bool:
        """Let the mode see the tick and, when it wants one, ask for a suggestion.

        True when the suggestion opened a conversation (the game pauses).
        """
        view = self.mode_view()
        switch = self.mode.observe(view)
        if switch is not None:
            self._log.switches.append(switch)
        if not self.mode.wants_suggestion(view) or self.runner.busy("suggest"):
            return False
        self.last_suggestion_tick = self.state.timestep
        situation = self._snapshot(self._situation())
        self.runner.submit("suggest", lambda: self.coordinator.suggest(situation),
                           self._reply, self.state.timestep, kind=RequestKind.SUGGEST.value)
        return self.conversation_open

    def _assign_free_chefs(self, graph: SubtaskGraph) -> None:
        """A free robot first takes the answer asked ahead for it, if still takeable; the
        free chefs left are asked for (the robot not while its next step is being asked
        ahead); then, if its step ends soon, the robot's next one is asked ahead."""
        self._take_prefetched(graph)
        if self.manager.free() and not self.runner.busy("assign"):
            if not self.reasoner.inline:
                self.manager.release_stale_human(graph, self._situation())
            skip = ("robot",) if self.ahead.covers_robot(self.manager.assigned_to("human")) \
                else ()
            situation = self.manager.prepare(graph, self._situation(), skip=skip)
            if situation is not None:
                situation = self._snapshot(situation)  # the loop goes on changing the graph
                request = self.reasoner.prepare(RequestKind.ASSIGN, situation)
                self._assign_for = situation.free
                self.runner.submit("assign", lambda: self.reasoner.run(request),
                                   lambda result: self._on_assignment(result, situation),
                                   self.state.timestep, kind=RequestKind.ASSIGN.value)
        if self.ahead.enabled:
            for record in self.ahead.ask(self._situation(), self._asking_for_robot(),
                                         self.kitchen, self.reasoner, self.runner,
                                         self.state.timestep):
                self._note_call(record)

    def _asking_for_robot(self) -> bool:
        return "robot" in self._assign_for and self.runner.busy("assign")

    def _take_prefetched(self, graph: SubtaskGraph) -> None:
        """The robot is free and its next assignment was asked ahead: apply the answer if
        it is still takeable now, else record it discarded (and ask as before)."""
        if not self.ahead.answered or "robot" not in self.manager.free():
            return  # (no situation is built on the ticks nothing waits)
        now = replace(self._situation(), free=self.manager.free())
        outcome = self.ahead.take(now, self.state.timestep)
        if outcome is None:
            return
        self._note_call(outcome.record)
        if outcome.answer is not None and (assignment := self.manager.apply_assignment(
                graph, outcome.answer, self.state, self.costs, outcome.record)):
            self._note_assignment(assignment)

    def _on_assignment(self, result: CallResult, asked: Situation) -> None:
        self._assign_for = ()
        graph = self.coordinator.graph
        assert graph is not None
        now = asked if self.reasoner.inline else (
            self.manager.prepare(graph, self._situation()) or self._situation())
        assignment = self.manager.finish(graph, result, now)
        if assignment is not None:
            self._note_assignment(assignment)

    def _note_assignment(self, a: Assignment) -> None:
        if a.robot is not None:
            self._log.assignments.append(("robot", a.robot, ""))
        if a.human is not None:
            self.suggested = a.human
            self.instruction = a.instruction or None
            self._instruction_by = who_answered([a.record]) if a.record is not None else ""
            self._new_human_assignment = True
            self._log.assignments.append(("human", a.human, a.instruction))

    def _show_instruction(self) -> None:
        """Show the Manager's instruction if the mode wants it; take it down once it is done."""
        human_task = self.manager.assigned_to("human")
        if human_task is None or self.suggested is None or human_task != self.suggested.id:
            self.shown_instruction = None  # done, or taken back
        if self.instruction and self.mode.shows_instruction(self.mode_view()) and \
                self.instruction != self.shown_instruction:
            self._say("instruction", self.instruction, answered_by=self._instruction_by)
            self.shown_instruction = self.instruction
            self._shown_for = self.suggested.id if self.suggested is not None else None
        self._new_human_assignment = False

    def _get_actions(self, graph: SubtaskGraph) -> dict[str, str]:
        human_action = self.human.act(self.human_view())
        if human_action not in ACTIONS:
            human_action = "stay"
        human_sid = self.manager.assigned_to("human")
        human_targets = tuple(graph.get(human_sid).targets) if human_sid in graph else ()
        robot_action = self.agent.act(self.state, graph, self.manager.assigned_to("robot"),
                                      human_targets)
        return {"robot": robot_action, "human": human_action}

    def _step_kitchen(self, actions: dict[str, str]) -> tuple[KitchenState, StepResult]:
        current_mode = self.mode.current()
        self.mode_ticks[current_mode] = self.mode_ticks.get(current_mode, 0) + 1
        previous = self.state
        result = self.kitchen.step(previous, self.seats.joint(actions))
        self.state = result.state
        self.score += result.reward
        return previous, result

    def _observe(self, graph: SubtaskGraph, previous: KitchenState, result: StepResult,
                 human_action: str, human_task: int | None, planned: int) -> None:
        """The Manager tracks status, the estimates learn, the next order comes up."""
        judging = self._situation(previous=previous, events=result.events) \
            if self.manager.use_judge else None
        self.changes = self.manager.observe(graph, result.events, self.state, judging)
        self._ask_the_judge()
        shown_done = self.estimates.human_ticked(
            self.state.timestep, graph, self.changes, human_action, human_task, planned,
            self._shown_for)
        if shown_done:
            self._shown_for = None
        if any(e.kind == EventKind.DELIVERED for e in result.events):
            self.soups = self.state.served
            self._next_order(graph)
        else:
            self._plan_ahead()

    def _ask_the_judge(self) -> None:
        """Judge the tick's status beside the loop, as for any call (one at a time)."""
        while self.manager.judgements:
            judgement = self.manager.judgements.pop(0)
            if self.runner.busy("judge"):
                continue  # still judging an earlier tick: this one goes unjudged
            request = self.reasoner.prepare(RequestKind.JUDGE, self._snapshot(
                judgement.situation))
            self.runner.submit("judge", lambda request=request: self.reasoner.run(request),
                               lambda result, j=judgement: self.manager.compare(j, result),
                               self.state.timestep, kind=RequestKind.JUDGE.value)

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
            self._note_call(result.record)
            if self.coordinator.add_lookahead(result.answer, order):
                self._log.revisions.append(("next soup planned ahead", None, []))

        self.runner.submit("lookahead", lambda: self.reasoner.run(request), done,
                           self.state.timestep, kind=RequestKind.GENERATE_GRAPH.value)

    def _next_order(self, graph: SubtaskGraph) -> None:
        """A soup was served: the graph moves on to the next order."""
        ahead = bool(graph.soup_nodes(graph.soup + 1))
        new = self.coordinator.finish_soup(self._situation())
        if ahead:
            self.manager.forget_missing(new)
        else:
            self.manager.reset()
            self.ahead.forget()
            self.suggested = self.instruction = self.shown_instruction = None
        self._log.revisions.append(("next order", None, [f"{len(new)} subtasks"]))

    def _hand_log_to_sink(self, tick: int, actions: dict[str, str], result: StepResult) -> None:
        if self.done:  # the last tick: it carries every call the trial will never apply
            self._close_calls()
        collected, self._log = self._log, TickLog()
        if self.sink is None or self.trial_id is None:
            return
        self.sink.record_tick(self.trial_id, collected.record(
            tick=tick, actions=actions, reward=result.reward, score=self.score,
            events=result.events, graph=self.coordinator.graph))

    def _close_calls(self) -> None:
        """Stop the call runner and note each call it sent whose answer the trial will
        never apply (``late``: answered or due after the last tick; ``cancelled``: still
        running), so every call sent is recorded and its fallback counted."""
        for record in [*self.runner.close(self.state.timestep),
                       *self.ahead.close(self.state.timestep)]:
            self._note_call(record)
        self._calls_closed = True

    def _write_leftovers(self) -> None:
        """A trial that ended before its last tick (aborted, abandoned) writes the calls
        and messages of the tick it stopped in as one closing row, where nobody moved."""
        leftover, self._log = self._log, TickLog()
        if self.sink is None or self.trial_id is None or not (leftover.calls or
                                                              leftover.messages):
            return
        self.sink.record_tick(self.trial_id, leftover.record(
            tick=self.state.timestep, actions={"robot": "stay", "human": "stay"}, reward=0,
            score=self.score, events=[], graph=self.coordinator.graph))

    # ---------------------------------------------------------------- run --
    def run(self) -> TrialSummary:
        """Play the trial to the end (virtual clock: as fast as possible)."""
        tick_s = self.layout.trial.tick_seconds
        try:
            self.start()
            next_wall = time.perf_counter()
            while self.tick():
                if not self.config.virtual_clock:
                    next_wall += tick_s
                    delay = next_wall - time.perf_counter()
                    if delay > 0:
                        time.sleep(delay)
                    # How late this tick starts against the schedule (the loop must not wait).
                    self.lateness_ms.append(max(0.0, time.perf_counter() - next_wall) * 1000)
        except HrtmlError:
            self.finish("aborted")
            raise
        except BaseException:
            self.finish("crashed")
            raise
        return self.finish("finished")

    def finish(self, status: str = "finished") -> TrialSummary:
        """End the trial (finished, aborted, crashed, abandoned) and close its calls: each
        call sent but never applied is recorded (late, cancelled) with the last tick."""
        self._close_calls()
        self.reasoner.close()
        if self.sink is not None and self.trial_id is not None:
            try:
                self._write_leftovers()
                self.sink.finish_trial(self.trial_id, self.score, self.soups, status=status)
            except HrtmlError as exc:
                log.warning("trial %s could not be closed as %s: %s", self.trial_id, status,
                            exc)
        return TrialSummary(
            trial_id=self.trial_id, layout=self.layout.name, mode=self.config.mode,
            score=self.score, soups=self.soups, ticks=self.state.timestep,
            robot_messages=self.robot_messages, human_messages=self.human_messages,
            fallbacks=self.fallbacks, calls=self.calls,
            wall_seconds=time.perf_counter() - self._started_at, status=status,
            extra={"mode_ticks": dict(self.mode_ticks), **self.estimates.summary(),
                   **self.ahead.stats()},
        )
