"""The Coordinator: builds the subtask graph and revises it through dialogue.

HRT-ML's decision tree: classify the human's message (1 structure change,
2 preference, 3 temporary subtask, 0 unsure -> ask a short question and
wait; a 0 whose words ask nothing is an answer, e.g. the next step for "what now?",
and waits for nothing), apply the matching revision, reply in one sentence. On request of the
feedback mode it also makes proactive suggestions, which the human accepts
("yes", "ok") or drops ("no").
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from hrtml_core.graph.graph import GraphError, SubtaskGraph
from hrtml_core.graph.revisions import Revision
from hrtml_core.graph.subtask import Status, Subtask, TaskType
from hrtml_core.reasoning.caller import CallRecord, Reasoner
from hrtml_core.reasoning.requests import (
    Classification,
    GraphAnswer,
    RequestKind,
    RevisionAnswer,
    Situation,
    SuggestionAnswer,
)

_YES = re.compile(r"^\s*(y|yes|yeah|yep|yup|ok|okay|k|sure|sounds good|good idea|do it|"
                  r"agreed|fine|alright|all right|let'?s do it|go ahead)\b", re.IGNORECASE)
_NO = re.compile(r"^\s*(n|no|nope|nah|not now|no thanks|don'?t|skip|never ?mind|forget it)"
                 r"\s*[.!]*\s*$", re.IGNORECASE)


def asks(text: str) -> bool:
    """Whether the robot's words ask something back (a question waits for its answer).

    A query-type-0 reply that asks nothing is an answer (the rules backend's next step
    for "what should I do?"): it leaves no question pending, so the human's next
    message is read on its own, not as the answer to a question never asked.
    """
    return "?" in text


@dataclass
class Reply:
    """What the robot says back, and what changed."""

    text: str
    kind: str
    """reply | question | answer (to a request for help; nothing pending) | suggestion | ack"""
    query_type: int | None = None
    changes: list[str] = field(default_factory=list)
    awaiting: bool = False
    """Whether the robot waits for the human's answer (the conversation stays open)."""
    revisions: list[Revision] = field(default_factory=list)
    calls: list[CallRecord] = field(default_factory=list)
    """The calls that produced this reply (who answered it: the backend, or a fallback)."""


def _note_key(s: Subtask) -> tuple[str, str | None, str]:
    return (s.task_type.value, s.item, s.name)


class Coordinator:
    """Owns the current subtask graph and the dialogue about it."""

    def __init__(self, reasoner: Reasoner, record: Callable[[CallRecord], None] | None = None,
                 on_suggestion: Callable[[bool], None] | None = None):
        self.reasoner = reasoner
        self.record = record or (lambda r: None)
        self.on_suggestion = on_suggestion or (lambda accepted: None)
        """Told whether each suggestion was accepted (adaptive modes rate the LLM by it)."""
        self.graph: SubtaskGraph | None = None
        self.soups = 0
        self.pending_question: str | None = None
        """The human message the robot asked about (the question is `asked`)."""
        self.asked: str | None = None
        self.pending_suggestion: SuggestionAnswer | None = None
        self._notes: dict[tuple[str, str | None, str], tuple[str, str | None]] = {}

    def _call(self, kind: RequestKind, situation: Situation,
              calls: list[CallRecord] | None = None):
        result = self.reasoner.call(kind, situation)
        self.record(result.record)
        if calls is not None:
            calls.append(result.record)
        return result.answer

    # ------------------------------------------------------------- graphs --
    def start_order(self, situation: Situation) -> SubtaskGraph:
        """Build the graph for the current order, keeping the human's notes."""
        answer = self._call(RequestKind.GENERATE_GRAPH, replace(situation, graph=None))
        assert isinstance(answer, GraphAnswer)
        subtasks = [s.model_copy(update={"status": Status.UNKNOWN, "assignee": None,
                                          "running_time": 0}) for s in answer.subtasks]
        for s in subtasks:
            kept = self._notes.get(_note_key(s))
            if kept and not s.notes:
                s.notes, s.preferred = kept[0], kept[1]
        self.graph = SubtaskGraph(subtasks, situation.layout, situation.order, soup=self.soups,
                                  costs=situation.costs)
        self.soups += 1
        return self.graph

    def lookahead_due(self, order) -> bool:
        """Whether it is time to plan the next soup: this one cooks and none is planned."""
        graph = self.graph
        if graph is None or order is None or graph.soup_nodes(graph.soup + 1):
            return False
        cook = next((s for s in graph.soup_nodes(graph.soup)
                     if s.task_type == TaskType.OPERATING), None)
        return cook is not None and cook.status == Status.SUCCESS

    def lookahead_situation(self, situation: Situation, order) -> Situation:
        """The situation to plan the next soup from (ask only when `lookahead_due`).

        The next soup uses another pot when there is one; otherwise its ingredients
        wait for this soup to leave the pot. It is served after this one.
        """
        return Situation(layout=situation.layout, state=situation.state,
                         costs=situation.costs, order=order, robot=situation.robot,
                         ticks_total=situation.ticks_total)

    def add_lookahead(self, answer: GraphAnswer, order) -> bool:
        """Fit the next soup's graph into the current one (new ids, pot, serving order)."""
        graph = self.graph
        if graph is None or graph.soup_nodes(graph.soup + 1):
            return False
        current = graph.soup_nodes(graph.soup)
        cook = next((s for s in current if s.task_type == TaskType.OPERATING), None)
        plate = next((s for s in current if s.task_type == TaskType.GETTING
                      and s.item == "soup"), None)
        serve = next((s for s in current if s.task_type == TaskType.PUTTING
                      and s.item == "soup"), None)
        if cook is None or plate is None or serve is None:
            return False
        base = graph.next_id()
        ids = {s.id: base + i for i, s in enumerate(answer.subtasks)}
        layout = graph.layout
        pots = [p.id for p in layout.pots]
        busy = set(cook.targets)
        free_pots = [p for p in pots if p not in busy]
        nodes = []
        for s in answer.subtasks:
            node = s.model_copy(update={
                "id": ids[s.id], "parents": [ids[p] for p in s.parents if p in ids],
                "status": Status.UNKNOWN, "assignee": None, "running_time": 0,
                "soup": graph.soup + 1})
            pot_targets = [t for t in node.targets if layout.positions[t].is_pot]
            if pot_targets:
                if free_pots:
                    node.targets = [t for t in node.targets if t not in busy]
                elif node.task_type == TaskType.PUTTING:
                    node.parents.append(plate.id)  # the pot must be emptied first
            if node.task_type == TaskType.PUTTING and node.item == "soup":
                node.parents.append(serve.id)  # serve in order
            kept = self._notes.get(_note_key(node))
            if kept and not node.notes:
                node.notes, node.preferred = kept
            nodes.append(node)
        try:
            graph.extend(nodes, order)
        except GraphError:
            return False
        return True

    def finish_soup(self, situation: Situation) -> SubtaskGraph:
        """The current soup was served: move on to the planned next one, or plan one."""
        graph = self.graph
        if graph is not None and graph.soup_nodes(graph.soup + 1):
            graph.drop_soup(graph.soup, situation.order)
            self.soups += 1
            return graph
        return self.start_order(situation)

    def _remember_notes(self) -> None:
        if self.graph is None:
            return
        for s in self.graph.subtasks:
            if (s.notes or s.preferred) and not s.temporary:
                self._notes[_note_key(s)] = (s.notes, s.preferred)

    def apply(self, revisions: list[Revision]) -> list[str]:
        """Apply revisions to the current graph (all or none); GraphError when refused."""
        if self.graph is None:
            raise GraphError(["there is no graph yet"])
        changes = self.graph.apply(revisions)
        self._remember_notes()
        return changes

    # ----------------------------------------------------------- dialogue --
    def on_message(self, text: str, situation: Situation) -> Reply:
        """Handle one human chat message; the reply carries the calls that made it."""
        calls: list[CallRecord] = []
        reply = self._read_message(text, situation, calls)
        reply.calls = calls
        return reply

    def _read_message(self, text: str, situation: Situation, calls: list[CallRecord]
                      ) -> Reply:
        text = text.strip()
        if self.pending_suggestion is not None:
            suggestion, self.pending_suggestion = self.pending_suggestion, None
            accepted = bool(_YES.match(text))
            self.on_suggestion(accepted)
            if accepted:
                return self._accept(suggestion)
            if _NO.match(text):
                return Reply("Okay, we keep the plan as it is.", "ack")
        history = situation.history
        if self.pending_question is not None and _NO.match(text):
            self.pending_question = self.asked = None
            return Reply("Okay, never mind.", "ack")
        asked = self.asked
        if self.pending_question is not None:
            # The message is read as the answer to the question, with the question in the
            # history (a backend reads "counter 10" against it); a message complete on its
            # own is a new instruction and replaces the question.
            history = [*history, f"human: {self.pending_question}", f"robot: {self.asked}"]
        self.pending_question = self.asked = None
        situation = replace(situation, message=text, history=history, graph=self.graph)
        cls = self._call(RequestKind.CLASSIFY, situation, calls)
        assert isinstance(cls, Classification)
        if cls.query_type == 0:
            question = cls.question or "Could you say that another way?"
            if not asks(question):  # an answer ("what now?" -> the next step): nothing pending
                return Reply(question, "answer", query_type=0)
            if asked is not None and question == asked:  # never the same question twice
                return Reply("Sorry, I still can't work that out. Could you tell me the whole "
                             "instruction again, in other words?", "question", query_type=0)
            self.pending_question, self.asked = text, question
            return Reply(question, "question", query_type=0, awaiting=True)
        answer = self._call(RequestKind.REVISE, replace(situation, query_type=cls.query_type),
                            calls)
        assert isinstance(answer, RevisionAnswer)
        try:
            changes = self.apply(list(answer.revisions))
        except GraphError as exc:  # checked before, but the graph may have moved on
            return Reply(f"Sorry, I can't change the plan that way: {exc.reasons[0]}", "reply",
                         query_type=cls.query_type)
        return Reply(answer.reply, "reply", query_type=cls.query_type, changes=changes,
                     revisions=list(answer.revisions))

    def suggest(self, situation: Situation) -> Reply | None:
        """A proactive suggestion; the next human message accepts or drops it.

        Asked about `situation.graph` when the caller gives one (a snapshot, for a call
        beside the loop), else about the current graph.
        """
        if situation.graph is None:
            situation = replace(situation, graph=self.graph)
        calls: list[CallRecord] = []
        answer = self._call(RequestKind.SUGGEST, situation, calls)
        assert isinstance(answer, SuggestionAnswer)
        text = " ".join(t for t in (answer.coordinator_suggestion,
                                    answer.preference_suggestion) if t)
        if not answer.revisions:
            return Reply(text, "suggestion", calls=calls) if text else None
        self.pending_suggestion = answer
        return Reply(text + " Shall we do that?", "suggestion", awaiting=True,
                     revisions=list(answer.revisions), calls=calls)

    def _accept(self, suggestion: SuggestionAnswer) -> Reply:
        try:
            changes = self.apply(list(suggestion.revisions))
        except GraphError as exc:
            return Reply(f"Things changed, so that no longer works ({exc.reasons[0]}).", "reply")
        return Reply("Great, I've updated our plan.", "reply", changes=changes,
                     revisions=list(suggestion.revisions))

    def dismiss(self) -> None:
        """The human closed the conversation without answering."""
        if self.pending_suggestion is not None:
            self.on_suggestion(False)
        self.pending_question = self.asked = None
        self.pending_suggestion = None
