"""The rules backend's status judge: exact, from the kitchen's events."""

from __future__ import annotations

from hrtml_core.graph.progress import finishes
from hrtml_core.graph.subtask import Status
from hrtml_core.reasoning.requests import Situation, StatusAnswer


def judge(situation: Situation) -> StatusAnswer:
    graph = situation.graph
    if graph is None:
        return StatusAnswer(finished_subtask_ids=[])
    done: list[int] = []
    for event in situation.events:
        if event.chef is None:
            continue
        who = "robot" if event.chef == situation.robot else "human"
        mine = situation.assigned.get(who)
        candidates = [graph.get(mine)] if mine is not None and mine in graph else []
        candidates += [s for s in graph.ready() if s.id != mine]
        for s in candidates:
            if s.status != Status.SUCCESS and s.id not in done and finishes(event, s):
                done.append(s.id)
                break
    return StatusAnswer(finished_subtask_ids=done)
