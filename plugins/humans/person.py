"""`sim`: a simulated person with limited knowledge, attention, pace and trust.

Each behaviour comes from one mechanism with its own parameter (docs/humans.md):

- **knowledge** (`knowledge`, `learning`): the facts of `knowledge.py`; a step whose
  facts are missing is invisible to the person's own choices; doing it teaches them;
  earlier trials teach each fact with chance `learning`; an unknown *place* costs
  `SEARCH_SECONDS` of looking the first time.
- **choosing** (`skill`; mistakes in mistakes.py): the nearest known step, the ones they said they would do
  first; with chance `SLIP + (1 - SLIP) * gap` a decision is a mistake (idling, a wrong
  ingredient into the pot, standing in the other chef's way), where
  `gap = max(0, 1 - skill / T)` is how far the kitchen's coordination demand T
  (`capability.task_complexity`) exceeds their skill. Following a trusted instruction
  is no decision of theirs: no mistake, which is why advice helps most where they are
  weakest.
- **reading** (`reading`): every robot message costs `(REACT + words * reading)
  * (1 + load)` seconds of standing still, answers and own messages `TYPE_FACTOR`
  times that per word typed; load is high when the kitchen is over their head and
  when their hands are full.
- **trust** (`trust`, `trust_rate`): the chance of following an instruction or
  accepting a suggestion; advice that proved right raises it, wrong or useless lowers it.
- **talk** (`initiative`): unprompted messages per minute, from `phrasings.py`.
- **asking** (`asking`): requests for help ("what should I do?") per minute while lost
  (nothing they know to do) with the chat open; the robot's answer is read and trusted
  as an instruction is.
- **checking**, **replan**, **overload**, **habit**: what an instruction costs the capable, what
  dropping one's own next step costs, losing one's step to a message when out of one's
  depth, and how little thought the next step of a role takes (docs/humans.md).
- **pace** (`pace`): seconds between key presses (lognormal around it); between
  presses the person stands still.

It sees only the screen: the kitchen, the plan, the robot's messages and its own
instruction as text (`reading.read_instruction`); never the mode or the Manager's pick.
"""

from __future__ import annotations

import math
import random
from typing import Any

from hrtml_plugins.humans.base import SimulatedHuman
from hrtml_plugins.humans.behaviour import Behaviour
from hrtml_plugins.humans.knowledge import Knowledge, Trust, facts_of
from hrtml_plugins.humans.mistakes import errand_action, start_mistake, start_wander
from hrtml_plugins.humans.phrasings import (
    HELP_ASKS,
    NO,
    PERSONAS,
    PHRASINGS,
    REQUEST_COOLDOWN_SECONDS,
    WHEN,
    YES,
    Persona,
    Phrasing,
)
from hrtml_plugins.humans.population import POPULATION_FILE, sample_population
from hrtml_plugins.humans.reading import find_step, read_instruction, words
from hrtml_plugins.humans.time_use import TimeUse
from pydantic import BaseModel, ConfigDict, Field

from hrtml_core.framework.capability import task_complexity
from hrtml_core.framework.humans import HumanView, RobotMessage
from hrtml_core.graph.progress import feasible
from hrtml_core.graph.subtask import OPEN_STATUSES, Status, Subtask, TaskType
from hrtml_core.kitchen.layout import Layout
from hrtml_core.reasoning.instructions import cost_from

SLIP = 0.05
"""Mistake chance per decision even for someone whose skill covers the kitchen."""
DECIDE_SECONDS = 0.75
"""Thinking what to do next, by oneself: `DECIDE_SECONDS * (1 + DECIDE_GAP * gap)`; an
instruction followed needs none."""
DECIDE_GAP = 1.0
"""How much longer a decision takes when the kitchen is over one's head (gap 1: twice)."""
SEARCH_SECONDS = 5.0
"""Looking for a station whose place one does not know, the first time."""
REACT_SECONDS = 0.2
"""Noticing a message at all, before reading its words."""
TYPE_FACTOR = 4.0
"""Typing a word takes this many times as long as reading one."""
ADVICE_PATIENCE_SECONDS = 15.0
"""Advice not carried out within this long is judged useless."""
BLOCKED_TALK = 10.0
"""Being blocked by the robot makes speaking up this many times as likely."""
REPLAN_SECONDS = 1.5
"""Default `replan`: dropping a plan of one's own for an instruction that names another step."""
OVERLOAD = 0.0
"""Default `overload`: chance scale of losing track when a message comes while overloaded.
Off (0) by default: with 0.5, six of the eight target figures moved away from the study on
the tuning seeds (docs/evaluation.md, the ablation); the mechanism stays for `--population`."""
CHECKING = 1.0
"""Default `checking`: the share of a decision's time a capable person spends weighing an
instruction before following it."""
HABIT = 0.2
"""Default `habit`: the share of a decision's time the next step of one's role takes."""
ASKING = 4.0
"""Default requests for help per lost minute: an assumption (docs/humans.md), not fitted."""
UNANSWERED = 3.0
"""Default `unanswered`: seconds a person waits for an answer to a message that gets none."""
UNANSWERED_WORDS = 4
"""Words of a message typed and left unanswered (the help asks and requests are 2-6)."""
PACE_SPREAD = 0.35
"""Lognormal shape of the time between key presses."""


class SimParams(BaseModel):
    """One person's settings; `prior_trials` is set per trial by the evaluation."""

    model_config = ConfigDict(extra="forbid")

    skill: float = Field(default=0.5, ge=0, le=1)
    knowledge: float = Field(default=0.7, ge=0, le=1)
    learning: float = Field(default=0.3, ge=0, le=1)
    trust: float = Field(default=0.7, ge=0, le=1)
    trust_rate: float = Field(default=0.3, ge=0, le=1)
    pace: float = Field(default=0.5, ge=0.05, le=5)
    reading: float = Field(default=0.15, ge=0, le=2)
    initiative: float = Field(default=0.5, ge=0, le=30)
    """Unprompted messages per minute (when the chat is open)."""
    asking: float = Field(default=ASKING, ge=0, le=60)
    """Requests for help per minute while lost (nothing they know to do), chat open."""
    replan: float = Field(default=REPLAN_SECONDS, ge=0, le=30)
    """Seconds to drop one's own next step for an instruction naming another, times
    `1 - gap` (a person out of their depth has little plan of their own to drop)."""
    overload: float = Field(default=OVERLOAD, ge=0, le=1)
    """A message read mid-step loses their step (and any instruction in it) with chance
    `overload * gap`: attention gives way only where the kitchen is over their head."""
    checking: float = Field(default=CHECKING, ge=0, le=1)
    """A followed instruction costs `checking * DECIDE_SECONDS * (1 - gap)`: the capable
    weigh it against their own view (it saves them no thinking); the lost take it as it is."""
    habit: float = Field(default=HABIT, ge=0, le=1)
    """The next step of a role they took on (said, or agreed to) takes `habit` of a
    decision's time: a division of labour spares deliberation."""
    unanswered: float = Field(default=UNANSWERED, ge=0, le=30)
    """Seconds spent waiting for an answer to something they wanted to say and got no
    answer to (the chat closed: HRT-ML's inactive robot answered nothing), on top of typing."""
    prior_trials: int = Field(default=0, ge=0, le=1000)


class SimHuman(SimulatedHuman):
    """A person at the keys: knows some of the kitchen, errs under load, reads slowly."""

    name = "sim"
    sample_population = staticmethod(sample_population)
    population_file = POPULATION_FILE
    """The fitted population (`hrtml calibrate` starts from it)."""
    experience_param = "prior_trials"
    """The param evaluation sets to the number of the participant's earlier trials."""

    def __init__(self, layout: Layout, chef: int, seed: int = 0,
                 params: dict[str, Any] | None = None) -> None:
        super().__init__(layout, chef, seed)
        self.params = p = SimParams.model_validate(params or {})
        root = random.Random(seed)
        # One stream per kind of choice (common random numbers): a mode that asks the
        # person more does not shift the draws of their own talk or their key presses.
        self._pick_rng, self._pace_rng, self._talk_rng, know_rng, self._advice_rng = (
            random.Random(root.getrandbits(64)) for _ in range(5))
        self._help_rng = random.Random(root.getrandbits(64))
        """Which words a request for help takes: asking does not shift what else they say."""
        self._attention_rng = random.Random(root.getrandbits(64))
        """Whether a message read mid-step loses their place (`overload`): one draw a message."""
        self.tick_s = layout.trial.tick_seconds
        self.demand = task_complexity(layout)
        self.gap = max(0.0, 1 - p.skill / self.demand) if self.demand > 0 else 0.0
        self.p_mistake = SLIP + (1 - SLIP) * self.gap
        self.knowledge = Knowledge.draw(layout, p.knowledge, p.learning, p.prior_trials,
                                        know_rng)
        self.trust = Trust(p.trust, p.trust_rate)
        self.persona: Persona = self._talk_rng.choice(PERSONAS)
        self._phrase_rng = random.Random(self._talk_rng.getrandbits(64))
        """What to say, apart from whether to speak (`_talk_rng`, one draw every tick)."""
        self.busy = 0
        """Ticks of reading, typing, looking or hesitating still ahead (the person stays)."""
        self.lost_ticks = 0
        """Ticks spent reading and typing (the evaluation's reading time)."""
        self.idle_ticks = 0
        self.mistakes: dict[str, int] = {"wander": 0, "wrong_ingredient": 0, "block": 0}
        self.robot_still_ticks = 0
        """Ticks the robot has not moved (a person sees it waiting on them)."""
        self._robot_cell: tuple[int, int] | None = None
        self.followed = self.ignored = 0
        self._next_press = 0.0
        self._errand: tuple[str, Any, int] | None = None
        """A mistake under way: (kind, what, until tick)."""
        self._advice: tuple[int, int] | None = None
        """(subtask id, tick) of the instruction being followed."""
        self._instruction: str | None = None
        self._agreed: set[int] | None = None
        self._said_at: dict[str, int] = {}
        self._last_plain: str | None = None
        self._talk_per_tick = min(1.0, p.initiative / 60 * self.tick_s)
        self._ask_per_tick = min(1.0, p.asking / 60 * self.tick_s)
        self.lost = False
        """Nothing they know to do at their last decision (a knowledge gap)."""
        self.asked_help = 0
        self._awaiting_help = False
        self._cooldown = round(REQUEST_COOLDOWN_SECONDS / self.tick_s)
        self.ticks = 0
        self.behaviour = Behaviour()
        """How they moved, as the authors' game logs count it (`behaviour.py`)."""
        self.use = TimeUse()
        """Where their ticks went and what advice came to (`time_use.py`)."""
        self._reading_left = 0
        """Of `busy`, the ticks still to read or type (the rest is thinking or re-planning)."""
        self._replan_left = 0
        self._waiting_left = 0
        """Of `busy`, the ticks still to wait for an answer that does not come."""
        self._hands_full = False
        self._tick_kind = "pace"

    # ---------------------------------------------------------------- cost --
    def load(self, view: HumanView | None = None) -> float:
        """0..1: half from the kitchen being over their head, half from busy hands."""
        hands = view is not None and view.state.chefs[view.chef].held is not None
        return min(1.0, 0.5 * self.gap + 0.5 * (hands or self.current is not None))

    def _ticks(self, seconds: float) -> int:
        return max(0, math.ceil(seconds / self.tick_s - 1e-9))

    def reading_ticks(self, text: str, view: HumanView | None = None) -> int:
        """Ticks to take in a message: noticing it, then its words, slower under load."""
        return self._ticks((REACT_SECONDS + words(text) * self.params.reading)
                           * (1 + self.load(view)))

    def typing_ticks(self, text: str, view: HumanView | None = None) -> int:
        return self._ticks(words(text) * self.params.reading * TYPE_FACTOR
                           * (1 + self.load(view)))

    def _spend(self, ticks: int) -> None:
        self.busy += ticks
        self.lost_ticks += ticks
        self._reading_left += ticks

    def _busy_kind(self) -> str:
        """What a still tick of `busy` is: reading first, then re-planning, else thinking."""
        if self._reading_left > 0:
            self._reading_left -= 1
            return "reading"
        if self._replan_left > 0:
            self._replan_left -= 1
            return "replanning"
        if self._waiting_left > 0:
            self._waiting_left -= 1
            return "waiting"
        return "thinking"

    def time_use(self) -> dict[str, int]:
        """The trial's tick and advice counts (`time_use.py`), stored by `hrtml eval`."""
        return self.use.figures()

    # ------------------------------------------------------------ advice ---
    def _take_in_instruction(self, view: HumanView) -> None:
        text, self._instruction = self._instruction, None
        intent = read_instruction(text) if text else None
        if intent is None:
            return
        step = find_step(intent, view.graph, view.layout)
        if step is None:  # nothing on the plan is what it says: misleading
            self.use.count("misleading")
            self.trust.proved_wrong()
            return
        own = self._own_next(view)
        contradicts = own is not None and own != step.id
        if contradicts:
            self.use.count("contradicted")
        if not self.trust.follows(self._advice_rng):
            self.ignored += 1
            self.use.count("ignored")
            return
        self.followed += 1
        self.use.count("followed")
        # Weighing it (the capable), and dropping the step they had in mind (re-planning).
        self.busy += self._ticks(self.params.checking * DECIDE_SECONDS * (1 - self.gap))
        if contradicts:
            ticks = self._ticks(self.params.replan * (1 - self.gap))
            self.busy += ticks
            self._replan_left += ticks
        self.commit(view, step.id)
        self._advice = (step.id, view.tick)
        self._errand = None

    def _own_next(self, view: HumanView) -> int | None:
        """The step they are on or would take by themselves now (None: none in mind)."""
        if self.still_good(view, self.current):
            return self.current
        options = self.options(view)
        return min(options, key=lambda s: self._rank(view, s)).id if options else None

    def _judge_advice(self, view: HumanView) -> None:
        """Advice carried out proved right; advice that came to nothing, wrong."""
        if self._advice is None or view.graph is None:
            return
        sid, since = self._advice
        node = view.graph.get(sid) if sid in view.graph else None
        if node is None or node.status == Status.SUCCESS:  # done (a new order: done too)
            self.knowledge.learn(facts_of(node, view.layout) if node else frozenset())
            self.trust.proved_right()
            self.use.count("right")
            self._advice = None
        elif self.current != sid or (view.tick - since) * self.tick_s > ADVICE_PATIENCE_SECONDS:
            self.trust.proved_wrong()  # it came to nothing: taken, impossible, or endless
            self.use.count("came_to_nothing")
            self._advice = None

    def _told(self) -> int | None:
        return self._advice[0] if self._advice is not None else None

    def _after_suggestion(self, view: HumanView) -> None:
        """An accepted suggestion shows on the plan; an empty one was useless."""
        if self._agreed is None or view.conversation_open or view.graph is None:
            return
        mine = {s.id for s in view.graph.subtasks if s.preferred == "human"}
        new = mine - self._agreed
        self._agreed = None
        if not new:
            self.use.count("useless")
            self.trust.proved_wrong()
            return
        for s in view.graph.subtasks:
            if s.id in new:
                self.knowledge.learn(facts_of(s, view.layout))

    # ----------------------------------------------------------- choosing --
    def options(self, view: HumanView, told: int | None = None) -> list[Subtask]:
        """Steps they would think of: known, doable in hand, not what they left to the robot.

        A person does not see which step the robot has picked, only what it holds: a step
        the robot is on counts as open unless the robot carries that step's item. The step
        they were told to do (`told`) needs no knowledge: the instruction fills the gap.
        """
        if view.graph is None:
            return []
        me = view.state.chefs[view.chef]
        robot = view.state.chefs[view.layout.seats.other(view.chef)]
        carried = getattr(robot.held, "name", None)
        out = []
        for s in view.graph.subtasks:
            mine = s.status in OPEN_STATUSES or (
                s.status == Status.EXECUTING and s.assignee in ("human", "robot"))
            if not mine or s.preferred == "robot" or s.task_type == TaskType.MOVING:
                continue
            if s.assignee == "robot" and s.item is not None and s.item == carried:
                continue
            if (s.id != told and not self._known(view, s)) or \
                    not feasible(s, me.held, view.layout):
                continue
            if cost_from(s, me.cell, view.costs) is not None:
                out.append(s)
        return out

    def still_good(self, view: HumanView, subtask_id: int | None) -> bool:
        graph = view.graph
        return subtask_id is not None and graph is not None and graph is self._graph \
            and subtask_id in graph and any(
                s.id == subtask_id for s in self.options(view, self._told()))

    def _known(self, view: HumanView, s: Subtask) -> bool:
        facts = facts_of(s, view.layout)
        return self.knowledge.knows(frozenset(f for f in facts if not f.startswith("place:")))

    def choose(self, view: HumanView) -> int | None:
        if self.still_good(view, self.current):
            return self.current
        options = self.options(view)
        self.lost = not options
        if not options:
            self.commit(view, None)
            self.idle_ticks += 1
            # Out of their depth, with nothing they know to do, people go and look around
            # (the logs: they moved most on hard); the others wait out of the way.
            if self._pick_rng.random() < self.gap:
                start_wander(self, view)
            return None
        pick = min(options, key=lambda s: self._rank(view, s))
        # A step of the role they took on (said, or agreed to) is routine: no weighing up.
        routine = pick.preferred == "human"
        self.use.count("decisions")
        if routine:
            self.use.count("routine")
        if self._pick_rng.random() < (SLIP if routine else self.p_mistake):
            self.commit(view, None)
            self._start_mistake(view)
            return None
        self.commit(view, pick.id)
        self.busy += self._ticks(DECIDE_SECONDS * (
            self.params.habit if routine else 1 + DECIDE_GAP * self.gap))
        unknown = frozenset(f for f in facts_of(pick, view.layout) if f.startswith("place:"))
        if not self.knowledge.knows(unknown):
            self.knowledge.learn(unknown)
            self.busy += self._ticks(SEARCH_SECONDS)
        return pick.id

    def _rank(self, view: HumanView, s: Subtask) -> tuple:
        """Their own order: emergencies, their role, then the nearest."""
        me = view.state.chefs[view.chef].cell
        return (s.status != Status.EMERGENCY, s.preferred != "human",
                cost_from(s, me, view.costs) or 0, s.id)

    def _start_mistake(self, view: HumanView) -> None:
        start_mistake(self, view)

    def _watch_robot(self, view: HumanView) -> None:
        cell = view.state.chefs[view.layout.seats.other(view.chef)].cell
        self.robot_still_ticks = self.robot_still_ticks + 1 if cell == self._robot_cell else 0
        self._robot_cell = cell
        me = view.state.chefs[view.chef].cell
        if self.robot_still_ticks and abs(me[0] - cell[0]) + abs(me[1] - cell[1]) == 1:
            self.use.blocking_robot += 1
        if self.agent.executor.status in ("blocked", "yielding"):
            self.use.blocked_by_robot += 1

    # --------------------------------------------------------------- act ---
    def act(self, view: HumanView) -> str:
        action = self._act(view)
        self.behaviour.note(action, view.tick, self.tick_s)
        self.use.tick(self._tick_kind)
        return action

    def _working_kind(self, view: HumanView, subtask: int | None) -> str:
        """A tick after a key press: a mistake, lost, or work (their own, or the robot's too)."""
        if self._errand is not None:
            return self._errand[0]
        if subtask is None:
            cooking = any(getattr(o, "is_cooking", False) for o in view.state.objects.values())
            return "idle_pot" if cooking else "idle"
        graph = view.graph
        node = graph.get(subtask) if graph is not None and subtask in graph else None
        return "duplicate" if node is not None and node.assignee == "robot" else "working"

    def _act(self, view: HumanView) -> str:
        self.ticks += 1
        self._hands_full = view.state.chefs[view.chef].held is not None
        self._watch_robot(view)
        if self._instruction is not None:
            self._take_in_instruction(view)
        self._after_suggestion(view)
        self._judge_advice(view)
        if self.busy > 0:
            self.busy -= 1
            self._tick_kind = self._busy_kind()
            return "stay"
        if view.tick < self._next_press:
            self._tick_kind = "pace"
            return "stay"
        gap = self.params.pace * math.exp(self._pace_rng.gauss(0, PACE_SPREAD))
        self._next_press = view.tick + max(1.0, gap / self.tick_s)
        if self._errand is not None:
            self._tick_kind = self._errand[0]
            action = errand_action(self, view)
            if action is not None:
                return action
        before = self.current
        subtask = self.choose(view)
        if self.busy > 0:  # a decision or a search just started (it ends on later ticks)
            self._tick_kind = "thinking"
            return "stay"
        if before is not None and before != subtask:
            self._learn_done(view, before)
        self._tick_kind = self._working_kind(view, subtask)
        return self.walk(view, subtask)

    def _learn_done(self, view: HumanView, sid: int) -> None:
        graph = view.graph
        if graph is not None and sid in graph and graph.get(sid).status == Status.SUCCESS:
            self.knowledge.learn(facts_of(graph.get(sid), view.layout))

    # ------------------------------------------------------------- talking --
    def hear(self, message: RobotMessage) -> None:
        super().hear(message)
        self._spend(self.reading_ticks(message.text))
        if message.kind == "instruction":
            self.use.count("instructions")
        lost = self._loses_track()
        if message.kind in ("instruction", "answer") and lost:
            self.use.count("missed")  # overloaded: the words did not register
        elif message.kind == "instruction":
            self._instruction = message.text
        elif message.kind == "answer" and self._awaiting_help:
            self._instruction = message.text  # the next step asked for: read as advice
        if message.kind in ("answer", "reply"):
            self._awaiting_help = False  # answered (a question back keeps them waiting)

    def _loses_track(self) -> bool:
        """Overload: a message read mid-step, in a kitchen over their head, may make them
        lose their step (they decide again, with its time and mistake chance) and miss
        what the message asked. Chance `overload * gap`; one draw per message."""
        draw = self._attention_rng.random()
        mid_step = self.current is not None or self._hands_full
        if not mid_step or draw >= self.params.overload * self.gap:
            return False
        self.use.count("lost_track")
        self.current = None
        self._advice = None  # forgotten, not proved wrong
        return True

    def take_messages(self, view: HumanView) -> list[str]:
        said = super().take_messages(view)
        for text in said:
            self._spend(self.typing_ticks(text, view))
        return said

    def answer(self, message: RobotMessage, view: HumanView) -> str | None:
        if message.kind == "suggestion":
            accept = self.trust.follows(self._advice_rng)
            self.use.count("suggestions")
            self.use.count("accepted" if accept else "refused")
            if accept and view.graph is not None:
                self._agreed = {s.id for s in view.graph.subtasks if s.preferred == "human"}
            return self._advice_rng.choice(YES if accept else NO)
        if message.kind == "question":
            return self.answer_question(self._last_plain)
        return None

    def _may_say(self, phrasing: Phrasing, view: HumanView) -> bool:
        if phrasing.kind == "preference":
            return phrasing.persona == self.persona and phrasing.text not in self._said_at \
                and self.knowledge.knows(frozenset(phrasing.needs))
        last = self._said_at.get(phrasing.text)
        return (last is None or view.tick - last >= self._cooldown) and \
            WHEN[phrasing.when](view)

    def keep_quiet(self, view: HumanView) -> None:
        """The chance of speaking is drawn every tick, chat or not (exact pairing).

        With the chat closed, what they would have said gets no answer (`unanswered`):
        they type it, wait for a reply that does not come, and go on alone."""
        draw = self._talk_rng.random()
        rate = self._talk_rate(view)
        if self.params.unanswered <= 0 or draw >= rate + self._ask_per_tick:
            return
        if draw >= rate and not self._would_ask(view):
            return
        if draw < rate and not any(self._may_say(p, view) for p in PHRASINGS):
            return
        last = self._said_at.get("unanswered")
        if last is not None and view.tick - last < self._cooldown:
            return
        self._said_at["unanswered"] = view.tick
        self.use.count("unanswered")
        typing = self._ticks(UNANSWERED_WORDS * self.params.reading * TYPE_FACTOR
                             * (1 + self.load(view)))
        waiting = self._ticks(self.params.unanswered)
        self._spend(typing)
        self.busy += waiting
        self._waiting_left += waiting

    def _talk_rate(self, view: HumanView) -> float:
        blocked = self.agent.executor.status == "blocked" and WHEN["robot_near"](view)
        return min(1.0, self._talk_per_tick * (BLOCKED_TALK if blocked else 1))

    def _would_ask(self, view: HumanView) -> bool:
        """Lost, following no advice, with no instruction on screen: they want help."""
        return self.lost and self._advice is None and view.instruction is None

    def initiate(self, view: HumanView) -> str | None:
        rate = self._talk_rate(view)
        draw = self._talk_rng.random()  # one draw a tick, as `keep_quiet`: exact pairing
        if draw >= rate:
            return self._ask_for_help(view) if draw < rate + self._ask_per_tick else None
        options = [p for p in PHRASINGS if self._may_say(p, view)]
        if not options:
            return None
        phrasing = self._phrase_rng.choice(options)
        self._said_at[phrasing.text] = view.tick
        self._last_plain = phrasing.plain
        return phrasing.text

    def _ask_for_help(self, view: HumanView) -> str | None:
        """Lost, and the chat open: "what should I do?" (not again within the cool-down).

        Not with an instruction on screen: it already says what the robot would have them do.
        """
        last = self._said_at.get("help")
        if not self._would_ask(view) or (last is not None and view.tick - last < self._cooldown):
            return None
        self._said_at["help"] = view.tick
        self._awaiting_help = True
        self.asked_help += 1
        self.use.count("help_asked")
        text = self._help_rng.choice(HELP_ASKS)
        self._last_plain = "what should I do?"
        return text
