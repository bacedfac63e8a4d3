"""What a person's hands did, counted as HRT-ML's authors' game logs count it.

Their game applied one action every 0.5 s; people stood still on 36-59 % of those
steps (easy 59 %, medium 46 %, hard 36 %), moved on 33-58 % and interacted 8-13
times a minute (issue 10). Our ticks are shorter (0.25 s on the study's layouts),
so `Behaviour` groups them into windows of `LOG_STEP_SECONDS`: a window is still
when every action in it was `stay`. `hrtml calibrate` fits the population's pace
to the still share (hrtml_study.toml, `[[behaviour]]`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

LOG_STEP_SECONDS = 0.5
"""One action of the authors' game: the window a still share is counted over."""
MOVES = frozenset({"up", "down", "left", "right"})


@dataclass
class Behaviour:
    """Still windows, moves and interacts of one trial."""

    windows: int = 0
    still_windows: int = 0
    interacts: int = 0
    moves: int = 0
    first_interact_s: float | None = None
    ticks: int = 0
    _window: int | None = None
    _window_moved: bool = False
    _tick_s: float = 0.25

    def note(self, action: str, tick: int, tick_seconds: float) -> None:
        """One tick's action (the game's tick number, so paused ticks are not counted)."""
        self._tick_s = tick_seconds
        self.ticks += 1
        per = max(1, round(LOG_STEP_SECONDS / tick_seconds))
        window = tick // per
        if window != self._window:
            self._close()
            self._window, self._window_moved = window, False
        if action != "stay":
            self._window_moved = True
        if action in MOVES:
            self.moves += 1
        elif action == "interact":
            self.interacts += 1
            if self.first_interact_s is None:
                self.first_interact_s = tick * tick_seconds

    def _close(self) -> None:
        if self._window is not None:
            self.windows += 1
            self.still_windows += not self._window_moved

    def figures(self) -> dict[str, float]:
        """still_share (0..1 of log steps), interacts_per_minute, first_interact_s."""
        windows = self.windows + (self._window is not None)
        still = self.still_windows + (self._window is not None and not self._window_moved)
        minutes = self.ticks * self._tick_s / 60
        return {"still_share": still / windows if windows else math.nan,
                "interacts_per_minute": self.interacts / minutes if minutes else math.nan,
                "first_interact_s": (self.first_interact_s if self.first_interact_s
                                     is not None else math.nan)}
