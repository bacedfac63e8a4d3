"""The three servers (play, study, replay) as `ServerConfig`s: what each tab gets.

Kept apart from `server` so the commands can check their options (layout,
mode, store, protocol) and fail with one line before the web extra is needed.
"""

from __future__ import annotations

from typing import Any

from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.web.game import Game, GameSettings, check_settings, describe_backend, open_store
from hrtml_core.web.messages import PLAY_KINDS, STUDY_KINDS
from hrtml_core.web.server import ServerConfig, needs_token, new_token


def _mark_crashed(db: str) -> None:
    """Trials a dead server left running are marked crashed before new ones start."""
    store = open_store(db)
    try:
        store.mark_crashed_trials()
    finally:
        store.close()


def play_server(pm: HrtmlPluginManager, *, layout: str, mode: str, llm: str, planner: str,
                seconds: float | None, host: str, port: int, db: str | None,
                judge: bool = False) -> tuple[ServerConfig, str]:
    backend, line = describe_backend(llm, pm)
    settings = GameSettings(layout=layout, mode=mode, llm=backend, planner=planner,
                            seconds=seconds, db=db, judge=judge)
    check_settings(settings, pm)
    if db is not None:
        _mark_crashed(db)

    def worker(emit: Any) -> Game:
        return Game(settings, emit, pm)

    config = ServerConfig(page="play", host=host, port=port, worker=worker,
                          allowed_kinds=PLAY_KINDS,
                          token=new_token() if needs_token(host) else None,
                          info={"layout": layout, "mode": mode, "backend": backend})
    return config, line


def study_server(pm: HrtmlPluginManager, protocol: Any, *, participant: str, db: str, llm: str,
                 host: str, port: int) -> tuple[ServerConfig, str]:
    from hrtml_core.web.study import check_participant
    from hrtml_core.web.study_tab import StudyTab

    backend, line = describe_backend(llm, pm)
    check_participant(participant)
    _mark_crashed(db)
    lock: dict[str, Any] = {}

    def worker(emit: Any) -> StudyTab:
        return StudyTab(protocol, pm, participant=participant, db=db, llm=backend, emit=emit,
                        lock=lock)

    config = ServerConfig(page="study", host=host, port=port, worker=worker,
                          allowed_kinds=STUDY_KINDS,
                          token=new_token() if needs_token(host) else None,
                          info={"participant": participant})
    return config, line


def replay_server(db: str, trial: int | None, *, host: str, port: int) -> ServerConfig:
    from hrtml_core.web import replay

    first = replay.check(db, trial)
    return ServerConfig(page="replay", host=host, port=port,
                        token=new_token() if needs_token(host) else None,
                        api={"trials": lambda: replay.trial_list(db),
                             "replay": lambda trial: replay.frames(db, int(trial))},
                        info={"trial": first})
