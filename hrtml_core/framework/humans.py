"""The human side of a session: an input source, a browser's or a simulated one.

A `Session` asks its human source for one action per tick and for the chat
messages typed since the last tick, and tells it what the robot says. The
same protocol serves a person at a browser (`hrtml_core.web.game.BrowserHuman`,
fed by the tab's WebSocket), scripted tests (`ScriptedHuman`) and simulated partners (plugins
registered through `register_human_models`, built by a `HumanFactory`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.state import KitchenState

if TYPE_CHECKING:
    from hrtml_core.graph.graph import SubtaskGraph
    from hrtml_core.planning.costs import CostTable


@dataclass
class RobotMessage:
    """Something the robot says: a reply, a question, a suggestion or an instruction."""

    tick: int
    kind: str
    text: str
    awaiting: bool = False
    answered_by: str = ""
    """Who produced it (`hrtml_core.reasoning.caller.who_answered`: the backend, or the
    rules fallback in its place); empty when no call was made (an acknowledgement)."""


@dataclass
class HumanView:
    """What the human (or a model of one) sees on a tick: what a person at the screen sees.

    The kitchen, the plan on screen, the instruction as the sentence shown, whether the
    chat is open. Not the feedback mode's name, nor the Manager's pick for the human
    (a model that wants it must read the instruction, as a person does).
    """

    layout: Layout
    state: KitchenState
    chef: int
    tick: int
    costs: CostTable
    graph: SubtaskGraph | None = None
    instruction: str | None = None
    """The instruction on screen, if the feedback mode shows one."""
    can_chat: bool = True
    conversation_open: bool = False


@runtime_checkable
class HumanSource(Protocol):
    def act(self, view: HumanView) -> str:
        """One of the six actions for this tick."""

    def take_messages(self, view: HumanView) -> list[str]:
        """Chat messages typed since the last call (answers to a question included)."""

    def hear(self, message: RobotMessage) -> None:
        """The robot said something."""


@runtime_checkable
class ReadingHuman(Protocol):
    """A human model that keeps count of the ticks it lost reading the robot's messages
    (the built-in `sim` does); evaluation stores it as the trial's reading time. Models
    without the count report none (0)."""

    lost_ticks: int


class HumanFactory(Protocol):
    """What `register_human_models` registers: builds one simulated partner for one trial.

    `chef` is the human's chef index (`layout.seats.human`), `seed` makes the model
    reproducible, `params` are the model's own settings (None: its defaults).
    """

    def __call__(self, layout: Layout, chef: int, seed: int,
                 params: dict[str, Any] | None = None) -> HumanSource: ...


class PopulationMember(Protocol):
    """One sampled participant: its id, the registered model that plays it, its params."""

    @property
    def id(self) -> str: ...

    @property
    def model(self) -> str: ...

    @property
    def params(self) -> Mapping[str, Any] | None: ...


class PopulationSampler(Protocol):
    """`sample_population(n, seed)`: n participants, the same ones for the same seed."""

    def __call__(self, n: int, seed: int) -> Sequence[PopulationMember]: ...


def population_sampler(factory: HumanFactory) -> PopulationSampler | None:
    """The factory's `sample_population`, if the model can sample a population (else None).

    A human model offers one as an attribute of its factory (the built-in
    `sim` does: `SimHuman.sample_population`); evaluation then gives each
    participant its own parameters instead of n copies of the model.
    """
    sampler = getattr(factory, "sample_population", None)
    return sampler if callable(sampler) else None


@dataclass
class ScriptedHuman:
    """A fixed script: actions by tick (then `default`), messages at given ticks.

    `actions` may also be a function of the view, for tests that react.
    """

    actions: list[str] | Callable[[HumanView], str] = field(default_factory=list)
    messages: dict[int, str] = field(default_factory=dict)
    answers: list[str] = field(default_factory=list)
    """Replies to the robot's questions and suggestions, in order."""
    default: str = "stay"
    heard: list[RobotMessage] = field(default_factory=list)

    def act(self, view: HumanView) -> str:
        if callable(self.actions):
            return self.actions(view)
        return self.actions[view.tick] if view.tick < len(self.actions) else self.default

    def take_messages(self, view: HumanView) -> list[str]:
        if view.conversation_open:
            return [self.answers.pop(0)] if self.answers else []
        msg = self.messages.pop(view.tick, None)
        return [msg] if msg else []

    def hear(self, message: RobotMessage) -> None:
        self.heard.append(message)
