"""What every simulated human shares: the legs, and how it picks work.

A simulated human sees what a player sees (the kitchen, the plan on screen,
the instruction when the feedback mode shows one) and nothing more. Its legs
are the robot's own executor (`RobotAgent`), so it walks, yields and parks as
well as the robot does: differences between models come from *what* they
choose to do and say, not from clumsier path finding.

Fairness: a model never learns the Manager's pick for the human or the mode's
name (`HumanView` has neither); it reads the instruction on screen as a sentence
(`reading.py`), and all other choices come from the plan and the state.
"""

from __future__ import annotations

import random
from typing import Any

from hrtml_plugins.planners.astar import AStarPlanner

from hrtml_core.framework.agent import RobotAgent
from hrtml_core.framework.humans import HumanView, RobotMessage
from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import feasible
from hrtml_core.graph.subtask import OPEN_STATUSES, Status, Subtask, TaskType
from hrtml_core.kitchen.layout import Layout
from hrtml_core.reasoning.instructions import cost_from

NEVER_MIND = "never mind"


def no_params(name: str, params: dict[str, Any] | None) -> None:
    """Models without settings refuse them, so a typo in a study file is not silently ignored."""
    if params:
        raise ValueError(f"human model {name!r} takes no params; got {sorted(params)}")


def _me(view: HumanView):
    return view.state.chefs[view.chef]


def takeable(view: HumanView, subtask: Subtask) -> bool:
    """Whether a player could start this subtask now: open, not the robot's, doable in hand.

    A subtask the Manager gave the human (EXECUTING, assignee "human") counts as
    open: on screen it is simply not done yet, and the ranking never favours it.
    Moves are the robot's temporary errands; "prefers robot" is the human's own
    word that the robot does it.
    """
    if subtask.status not in OPEN_STATUSES and not (
            subtask.status == Status.EXECUTING and subtask.assignee == "human"):
        return False
    if subtask.assignee == "robot" or subtask.preferred == "robot":
        return False
    if subtask.task_type == TaskType.MOVING:
        return False
    me = _me(view)
    return feasible(subtask, me.held, view.layout) and \
        cost_from(subtask, me.cell, view.costs) is not None


def candidates(view: HumanView) -> list[Subtask]:
    """The subtasks this human may take now, read from the plan on screen."""
    if view.graph is None:
        return []
    return [s for s in view.graph.subtasks if takeable(view, s)]


def rank_key(view: HumanView, subtask: Subtask) -> tuple:
    """Most useful first: emergencies, the human's own stated preferences, priority, then cost."""
    cost = cost_from(subtask, _me(view).cell, view.costs)
    return (subtask.status != Status.EMERGENCY, subtask.preferred != "human",
            -subtask.priority, 10**6 if cost is None else cost, subtask.id)


def robot_targets(view: HumanView) -> tuple[int, ...]:
    """Where the robot is heading: the targets of what the plan shows it doing."""
    if view.graph is None:
        return ()
    return tuple(t for s in view.graph.subtasks if s.assignee == "robot" for t in s.targets)


def best(view: HumanView, options: list[Subtask]) -> Subtask | None:
    return min(options, key=lambda s: rank_key(view, s)) if options else None


class SimulatedHuman:
    """Legs, a commitment to one subtask at a time, and the bookkeeping of what was said.

    Subclasses decide which subtask (`choose`), how to answer (`answer`) and what
    to say unprompted (`initiate`). The commitment matters: re-choosing every
    tick would make the model dither between equally good subtasks.
    """

    name = "simulated"

    def __init__(self, layout: Layout, chef: int, seed: int = 0) -> None:
        self.layout = layout
        self.chef = chef
        self.seed = seed
        # Not `seed` itself: the robot's executor is seeded with the trial seed, and two
        # executors with the same random back-offs mirror each other in a doorway forever.
        self.agent = RobotAgent(layout, AStarPlanner(), chef,
                                seed=random.Random(f"human-legs-{seed}").getrandbits(32))
        self.heard: list[RobotMessage] = []
        self.said: list[str] = []
        self.current: int | None = None
        """The subtask id this human is working on (in `_graph`)."""
        self._graph: SubtaskGraph | None = None
        self._pending: RobotMessage | None = None
        self._questions_left = 1

    # ------------------------------------------------------------ choosing --
    def still_good(self, view: HumanView, subtask_id: int | None) -> bool:
        """The committed subtask is still worth doing (same graph, not done, not taken)."""
        graph = view.graph
        return subtask_id is not None and graph is not None and graph is self._graph \
            and subtask_id in graph and takeable(view, graph.get(subtask_id))

    def commit(self, view: HumanView, subtask_id: int | None) -> None:
        self._graph = view.graph
        self.current = subtask_id

    def choose(self, view: HumanView) -> int | None:
        """The subtask to work on this tick (None: nothing, park out of the way)."""
        raise NotImplementedError

    def walk(self, view: HumanView, subtask_id: int | None) -> str:
        """One action toward the subtask; with None the agent puts strays down and parks.

        Parking keeps off the robot's way to what it is doing, as shown on the plan.
        """
        return self.agent.act(view.state, view.graph, subtask_id, robot_targets(view))

    def act(self, view: HumanView) -> str:
        return self.walk(view, self.choose(view))

    # ------------------------------------------------------------- talking --
    def hear(self, message: RobotMessage) -> None:
        self.heard.append(message)
        if message.awaiting:
            self._pending = message

    def take_messages(self, view: HumanView) -> list[str]:
        if view.conversation_open:
            pending, self._pending = self._pending, None
            if pending is None:
                return []
            text = self.answer(pending, view)
        else:
            if not view.can_chat:
                self.keep_quiet(view)
            text = self.initiate(view) if view.can_chat else None
            if text:
                self._questions_left = 1
        if not text:
            return []
        self.said.append(text)
        return [text]

    def keep_quiet(self, view: HumanView) -> None:
        """A tick with the chat closed: nothing is said (a model with random talk draws
        its chance anyway, so its talk later on does not depend on when the chat was open)."""

    def answer(self, message: RobotMessage, view: HumanView) -> str | None:
        """The reply to a question or suggestion the robot waits on (None: say nothing)."""
        return None

    def answer_question(self, restatement: str | None) -> str | None:
        """A restatement once, else "never mind"; a second question in a row gets silence.

        The robot may ask again after "never mind"; answering every time would loop,
        so the model then lets the session drop the question.
        """
        if self._questions_left <= 0:
            return None
        self._questions_left -= 1
        return restatement or NEVER_MIND

    def initiate(self, view: HumanView) -> str | None:
        """Something to tell the robot unprompted (None: nothing)."""
        return None
