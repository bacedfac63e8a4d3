"""The Manager's order of preference among the subtasks a chef may take (HRT-ML's rules).

Shared by the rules backend, which assigns the best-ranked one (`rules/assign.pick`),
and the assign schema, which admits only the few best-ranked ones (`schemas._assign`):
a model then chooses among sensible options instead of any open subtask, by the same
cost/progress ranking, without being handed the rules' pick.
"""

from __future__ import annotations

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.progress import leads_on
from hrtml_core.graph.subtask import Status, Subtask

FAR = 10_000
"""The cost that ranks an unreachable subtask last."""


def rank(s: Subtask, who: str, cost: int | None, claimed: bool, leads: bool) -> tuple:
    """The sort key of subtask `s` for chef `who` (lower is better), in order:
    an emergency for me; the soup on the stove before the next one; not one the other
    chef's preference still holds (`claimed`); a step whose next one can follow
    (`leads`: `graph.progress.leads_on`; a fetch whose item would wait in the hands
    comes after); one I prefer; higher priority; lower cost; the id."""
    emergency_for_me = s.status == Status.EMERGENCY and (s.preferred in (None, who)
                                                         or s.assignee == who)
    return (
        not emergency_for_me,
        s.soup,
        claimed,
        not leads,
        s.preferred != who,
        -s.priority,
        FAR if cost is None else cost,
        s.id,
    )


def best_first(options: list[tuple[Subtask, int]], who: str, graph: SubtaskGraph
               ) -> list[Subtask]:
    """`options` (subtask, cost from the chef) best-ranked first, a preference of the
    other chef counting as `claimed`."""
    def key(option: tuple[Subtask, int]) -> tuple:
        node, cost = option
        return rank(node, who, cost, node.preferred not in (None, who),
                    leads_on(node, graph))
    return [node for node, _ in sorted(options, key=key)]


__all__ = ["FAR", "best_first", "rank"]
