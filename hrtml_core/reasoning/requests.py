"""Reasoning requests: one shape for every call the Coordinator and Manager make.

A request has a kind, a structured context (pydantic: what the prompts are
rendered from and what the store logs), the live `Situation` (the objects the
rules backend computes from: layout, state, graph, cost table) and the
pydantic response model every backend must fill.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from hrtml_core.graph.revisions import Revision
from hrtml_core.graph.subtask import Role, Subtask
from hrtml_core.kitchen.seats import Seats

if TYPE_CHECKING:
    from hrtml_core.graph.graph import SubtaskGraph
    from hrtml_core.kitchen.layout import Layout, Order
    from hrtml_core.kitchen.state import Event, KitchenState
    from hrtml_core.planning.costs import CostTable


class RequestKind(StrEnum):
    GENERATE_GRAPH = "generate_graph"
    CLASSIFY = "classify_message"
    REVISE = "revise_graph"
    SUGGEST = "suggest"
    ASSIGN = "assign"
    JUDGE = "judge_status"


# ------------------------------------------------------------ responses ----

def _not_a_bool(value: Any) -> Any:
    """JSON's true and false are not numbers (pydantic would read true as 1)."""
    if isinstance(value, bool):
        raise ValueError("expected a number, not true or false")  # noqa: TRY004 - pydantic reports ValueError
    return value


Number = Annotated[int, BeforeValidator(_not_a_bool)]
"""An id or a label in an answer: an integer (``"3"`` is read as 3), never a boolean."""

class Answer(BaseModel):
    """What every answer shares: unknown fields are refused, and a field whose absence
    would stand for a decision (assign nobody, nothing finished, no change) is required,
    so ``{}`` or an object of other fields is an invalid answer that is asked again
    (and, at the end, replaced by the fallback), never a silent "do nothing"."""

    model_config = ConfigDict(extra="forbid")


class GraphAnswer(Answer):
    """Answer to GENERATE_GRAPH: the subtasks of the graph for the current order."""

    subtasks: list[Subtask] = Field(max_length=40)


class Classification(Answer):
    """Answer to CLASSIFY: HRT-ML's query types.

    1 structure change, 2 preference, 3 temporary subtask, 0 unsure (then
    `question` is a short clarifying question for the human; the game check asks for it).
    """

    query_type: Annotated[Literal[0, 1, 2, 3], BeforeValidator(_not_a_bool)]
    question: str = Field(default="", max_length=200)


class RevisionAnswer(Answer):
    """Answer to REVISE: the graph changes and one short sentence back to the human."""

    reply: str = Field(max_length=200)
    revisions: list[Revision] = Field(max_length=12)


class SuggestionAnswer(Answer):
    """Answer to SUGGEST: HRT-ML's two proactive suggestions plus the change to accept."""

    coordinator_suggestion: str = Field(max_length=200)
    preference_suggestion: str = Field(default="", max_length=200)
    revisions: list[Revision] = Field(max_length=12)


class AssignmentAnswer(Answer):
    """Answer to ASSIGN: a subtask (or null) for each chef and an instruction for the human.

    Both picks are required: null is an explicit "nothing for this chef", and an answer
    that gives nobody anything while a free chef could take a ready subtask is refused
    by the game check.
    """

    robot_subtask: Number | None
    human_subtask: Number | None
    instruction: str = Field(default="", max_length=200)


class StatusAnswer(Answer):
    """Answer to JUDGE: which subtasks the last interacts finished (``[]``: none)."""

    finished_subtask_ids: list[Number] = Field(max_length=20)


RESPONSE_MODELS: dict[RequestKind, type[BaseModel]] = {
    RequestKind.GENERATE_GRAPH: GraphAnswer,
    RequestKind.CLASSIFY: Classification,
    RequestKind.REVISE: RevisionAnswer,
    RequestKind.SUGGEST: SuggestionAnswer,
    RequestKind.ASSIGN: AssignmentAnswer,
    RequestKind.JUDGE: StatusAnswer,
}


# -------------------------------------------------------------- context ----

class ChefView(BaseModel):
    role: Role
    cell: tuple[int, int]
    facing: str
    holding: str
    subtask: int | None = None


class KitchenView(BaseModel):
    """The kitchen as prompts describe it."""

    layout: str
    tick: int
    ticks_left: int
    recipe: str
    positions: list[str]
    """One line per position: "7: counter at (3, 0), holding an onion"."""
    chefs: list[ChefView]
    picture: str
    places: list[str] = Field(default_factory=list)
    """The fixed places by kind, "pots: 3, 24" (the same all trial: a static prompt part)."""
    contents: list[str] = Field(default_factory=list)
    """What lies on counters and in pots now: "counter 7: an onion"."""


class Context(BaseModel):
    """The structured context of a request (rendered into prompts, logged in the store)."""

    kitchen: KitchenView
    graph: str = ""
    message: str = ""
    history: list[str] = Field(default_factory=list)
    query_type: int | None = None
    free: list[Role] = Field(default_factory=list)
    events: list[str] = Field(default_factory=list)
    extra: dict[str, Any] = Field(default_factory=dict)


@dataclass(frozen=True)
class Situation:
    """The live objects behind a request, for the rules backend and for checking answers.

    Frozen: each request builds its own with `dataclasses.replace`, so a situation handed
    to a call beside the loop never changes under it.
    """

    layout: Layout
    state: KitchenState
    costs: CostTable
    order: Order | None
    graph: SubtaskGraph | None = None
    robot: int = 0
    message: str = ""
    history: list[str] = field(default_factory=list)
    query_type: int | None = None
    free: tuple[Role, ...] = ()
    events: list[Event] = field(default_factory=list)
    previous: KitchenState | None = None
    assigned: dict[str, int | None] = field(default_factory=dict)
    """Subtask id per chef ("robot", "human") as the Manager has it."""
    ticks_total: int | None = None
    """The trial's length in ticks (None: the layout's own)."""

    @property
    def seats(self) -> Seats:
        return Seats(self.robot)

    @property
    def taken(self) -> set[int]:
        """The subtask ids a chef is on (`assigned`, without the free ones)."""
        return {sid for sid in self.assigned.values() if sid is not None}

    @property
    def human(self) -> int:
        return self.seats.human

    def chef_index(self, who: Role) -> int:
        return self.seats.index(who)


@dataclass
class Request:
    kind: RequestKind
    context: Context
    situation: Situation
    messages: list[dict[str, str]] = field(default_factory=list)
    """Chat messages rendered from the prompt set (LLM backends use these)."""
    asking: str = ""
    """The part being asked right now, set by a backend made of several before it asks
    one (``local+rules`` names its model): a call that times out or fails there is
    recorded against that part, not the combined backend."""

    @property
    def response_model(self) -> type[BaseModel]:
        return RESPONSE_MODELS[self.kind]


@dataclass
class Completion:
    """What a backend returns: a filled response model or raw JSON text, and its usage."""

    answer: BaseModel | None = None
    text: str | None = None
    tokens_in: int = 0
    tokens_out: int = 0
    virtual_seconds: float = 0.0
    """Time the answer stands for without having taken it (a simulated backend's latency):
    charged to the call's latency, its deadline and, on the virtual clock, the game."""
    source: str = ""
    """Which part answered, for a backend made of several (``local+rules``: ``rules`` or
    the model's name); empty: the backend itself."""
    confidence: float | None = None
    """How sure the backend was of its first choice (a label's share of the probability
    of all labels), when it can tell; a router may ignore an unsure answer."""
