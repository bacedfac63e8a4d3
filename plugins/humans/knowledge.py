"""What a simulated person knows about the kitchen, and how much they trust the robot.

Knowledge is a set of facts, each one a reader can check against a step of the
recipe:

| fact | needed to | |
| --- | --- | --- |
| `recipe:ITEM` | get ITEM, put it in a pot | the order uses ITEM (a novice may miss the tomato) |
| `place:KIND` | go to a dispenser, the pot, the window | where that station is |
| `step:cook` | start cooking | a full pot must be started |
| `step:plate` | get a dish, take the soup | soup leaves the pot on a dish |
| `handoff` | use a counter to pass an item | counters can hand items over |

A person never picks by themselves a step whose facts they lack (they do not
know it is there to do); an instruction or an accepted suggestion can still
lead them to it, and doing a step teaches its facts for the rest of the trial.
Across a participant's trials each fact is learned with chance `learning` per
earlier trial (the study randomised trial order for this reason; the evaluation
gives all modes of a layout the same experience, see docs/evaluation.md).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from hrtml_core.graph.subtask import Subtask, TaskType
from hrtml_core.kitchen.layout import Layout

INGREDIENTS = ("onion", "tomato")


def facts_of(subtask: Subtask, layout: Layout) -> frozenset[str]:
    """The facts a person needs to think of doing `subtask` by themselves."""
    tiles = {layout.position(t).tile.value for t in subtask.targets}
    item = subtask.item
    if subtask.task_type == TaskType.MOVING:
        return frozenset()
    if "X" in tiles:  # a counter: a hand-off
        return frozenset({"handoff"})
    if subtask.task_type == TaskType.OPERATING:
        return frozenset({"step:cook", "place:pot"})
    if item in INGREDIENTS:
        return frozenset({f"recipe:{item}", "place:pot" if "P" in tiles else f"place:{item}"})
    if item == "dish":
        return frozenset({"step:plate", "place:dish"})
    if item == "soup":
        return frozenset({"step:plate", "place:serve" if "S" in tiles else "place:pot"})
    return frozenset()


def layout_facts(layout: Layout) -> tuple[str, ...]:
    """Every fact that can be missing on this layout.

    The recipe facts only of mixed orders: a soup of one ingredient is plain from the
    order's picture, the second ingredient of a mixed one is what novices miss.
    """
    items = sorted({i for o in layout.orders for i in o.ingredients})
    mixed = any(len(set(o.ingredients)) > 1 for o in layout.orders)
    return (*(f"recipe:{i}" for i in items if mixed), *(f"place:{i}" for i in items),
            "place:dish", "place:pot", "place:serve", "step:cook", "step:plate", "handoff")


@dataclass
class Knowledge:
    """The facts known now; drawn per trial from prior knowledge and earlier trials."""

    known: set[str] = field(default_factory=set)
    relevant: frozenset[str] | None = None
    """The facts that can be missing here (`layout_facts`); any other counts as known."""
    learned: list[str] = field(default_factory=list)
    """Facts learned during this trial, in order."""

    @classmethod
    def draw(cls, layout: Layout, knowledge: float, learning: float, prior_trials: int,
             rng: random.Random) -> Knowledge:
        """Each fact known with chance 1 - (1 - knowledge) (1 - learning)^prior_trials."""
        p = 1 - (1 - knowledge) * (1 - learning) ** max(0, prior_trials)
        facts = layout_facts(layout)
        return cls({f for f in facts if rng.random() < p}, relevant=frozenset(facts))

    def knows(self, facts: frozenset[str]) -> bool:
        missing = facts - self.known
        return not missing or (self.relevant is not None and not missing & self.relevant)

    def learn(self, facts: frozenset[str]) -> None:
        for f in sorted(facts - self.known):
            self.known.add(f)
            self.learned.append(f)


@dataclass
class Trust:
    """Willingness to follow the robot's advice, moved by how advice turned out.

    Right advice moves it `rate` of the way up to 1; wrong or useless advice
    `rate` of the way down to 0 (a person forgives less than they trust:
    the loss is doubled).
    """

    value: float
    rate: float
    good: int = 0
    bad: int = 0

    def proved_right(self) -> None:
        self.good += 1
        self.value += self.rate * (1 - self.value)

    def proved_wrong(self) -> None:
        self.bad += 1
        self.value -= min(1.0, 2 * self.rate) * self.value

    def follows(self, rng: random.Random) -> bool:
        return rng.random() < self.value
