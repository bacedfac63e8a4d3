"""A recorded trial, frame by frame, from the store alone.

The kitchen is deterministic, so the frames are the stored joint actions
re-stepped from the layout; dialogue and graphs are read from the store.
Web trials store the graph whenever a status changes, so their graph is
right at every tick; other trials show the graph of their last revision.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.web import WebError
from hrtml_core.web.game import open_store, replay_kitchen
from hrtml_core.web.view import layout_json, state_json, stored_graph_json


def _open(db: str) -> Any:
    if not Path(db).is_file():
        raise WebError(f"no store at {db}")
    return open_store(db)


def check(db: str, trial: int | None) -> int:
    """The trial to show first (the latest when none is named); one clear error otherwise."""
    store = _open(db)
    try:
        trials = store.trials()
        if not trials:
            raise WebError(f"{db} has no trials to replay")
        if trial is None:
            return trials[-1].id
        if trial not in {t.id for t in trials}:
            raise WebError(f"no trial {trial} in {db} (trials {trials[0].id}-{trials[-1].id})")
        return trial
    finally:
        store.close()


def trial_list(db: str) -> list[dict[str, Any]]:
    store = _open(db)
    try:
        return [{"id": t.id, "layout": t.layout, "mode": t.mode, "human": t.human,
                 "participant": t.participant, "status": t.status, "score": t.score,
                 "ticks": t.ticks_done} for t in store.trials()]
    finally:
        store.close()


def frames(db: str, trial_id: int) -> dict[str, Any]:
    """Everything the replay page needs for one trial, in one JSON document."""
    store = _open(db)
    try:
        trial = store.trial(trial_id)
        ticks = store.ticks(trial_id)
        messages = store.messages(trial_id)
        revisions = store.revisions(trial_id)
    finally:
        store.close()
    try:
        layout, kitchen = replay_kitchen(trial.layout)
    except (HrtmlError, OSError) as error:  # a layout file that is not at hand any more
        raise WebError(f"cannot load layout {trial.layout!r} of trial {trial_id}: {error}") \
            from None
    total = trial.ticks_planned
    state = kitchen.reset()
    out = [state_json(layout, state, score=0, ticks_total=total)]
    consistent = True
    for row in ticks:
        joint = (row.robot_action, row.human_action) if layout.robot == 0 else \
            (row.human_action, row.robot_action)
        result = kitchen.step(state, joint)
        state = result.state
        consistent &= result.reward == row.reward
        out.append(state_json(layout, state, score=row.score, ticks_total=total))
    graphs = []
    for rev in revisions:
        graph = stored_graph_json(rev.graph)
        if graph is not None:
            graphs.append({"frame": 0 if not graphs else rev.tick + 1, "graph": graph,
                           "reason": rev.reason})
    return {"trial": {"id": trial.id, "layout": trial.layout, "mode": trial.mode,
                      "human": trial.human, "participant": trial.participant,
                      "status": trial.status, "score": trial.score},
            "layout": layout_json(layout), "frames": out, "graphs": graphs,
            "messages": [{"tick": m.tick, "sender": m.sender, "kind": m.kind, "text": m.text}
                         for m in messages],
            "consistent": consistent}
