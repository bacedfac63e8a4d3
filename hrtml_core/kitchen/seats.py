"""Who sits where: the robot's and the human's chef indices, and joint actions by role.

The kitchen knows chefs by index (0, 1); everything above it speaks of roles.
`Seats` is the one place that turns one into the other, so no code does
`1 - robot` arithmetic, and a joint action is built from a dict keyed by role
(as PettingZoo keys actions by agent).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

Role = Literal["robot", "human"]
ROLES: tuple[Role, Role] = ("robot", "human")


@dataclass(frozen=True)
class Seats:
    robot: int = 0

    def __post_init__(self) -> None:
        if self.robot not in (0, 1):
            raise ValueError(f"the robot's chef index is 0 or 1, not {self.robot!r}")

    @property
    def human(self) -> int:
        return 1 - self.robot

    def index(self, role: str) -> int:
        """The chef index of a role."""
        if role == "robot":
            return self.robot
        if role == "human":
            return self.human
        raise ValueError(f"unknown role {role!r}; roles: robot, human")

    def role(self, chef: int) -> Role:
        """The role of a chef index."""
        return "robot" if chef == self.robot else "human"

    def other(self, chef: int) -> int:
        """The other chef's index."""
        return 1 - chef

    def joint(self, actions: Mapping[str, str]) -> tuple[str, str]:
        """The kitchen's joint action (by chef index) from actions keyed by role."""
        robot, human = actions["robot"], actions["human"]
        return (robot, human) if self.robot == 0 else (human, robot)
