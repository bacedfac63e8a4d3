"""The robot's motion layer: the Manager's `Goal` in, one action per tick out.

| module | |
| --- | --- |
| `goal` | `Goal`, `Status`, and which of a goal's targets to head for (`TargetChooser`) |
| `executor` | `RobotExecutor`: one action per tick, replanning around the human |
| `yielding` | reading the human from states (`HumanWatch`) and stepping aside (`Yielder`) |
| `floor_search` | walks over the floor around the human's cell (`FloorSearch`), cached |
"""

from hrtml_core.framework.robot.executor import RobotExecutor
from hrtml_core.framework.robot.goal import Goal, Status

__all__ = ["Goal", "RobotExecutor", "Status"]
