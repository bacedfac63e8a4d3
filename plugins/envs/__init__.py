"""The kitchen for learning agents: a PettingZoo ParallelEnv and a Gymnasium env.

    from hrtml_plugins.envs import KitchenParallelEnv, KitchenGymEnv
    env = KitchenParallelEnv(layout="easy")          # both chefs, PettingZoo
    env = KitchenGymEnv(layout="easy")               # the human's seat, the robot as partner

Both are registered as plugins of kind `env` (`pm.registry("env").get("parallel")(...)`,
`"single"`), and importing `hrtml_plugins.envs.single` registers `hrtml/Kitchen-v0` with
Gymnasium. pettingzoo, gymnasium and numpy (the `envs` extra) are imported only when an env
is built, never by the plugin manager, so `hrtml --help` stays fast; without them, building
one is a one-line error naming the extra. See docs/envs.md.
"""

from __future__ import annotations

import importlib
from typing import Any

from hrtml_core.errors import HrtmlError
from hrtml_core.hookspecs import Register, hookimpl

_CLASSES = {"KitchenParallelEnv": "parallel", "KitchenGymEnv": "single"}
__all__ = ["KitchenGymEnv", "KitchenParallelEnv", "make_parallel", "make_single",
           "register_envs"]


def _module(name: str) -> Any:
    try:
        return importlib.import_module(f"hrtml_plugins.envs.{name}")
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] in ("pettingzoo", "gymnasium", "numpy"):
            raise HrtmlError(f"the envs need {exc.name.split('.')[0]}: "
                             "pip install 'hrtml[envs]'") from None
        raise


def make_parallel(**kwargs: Any) -> Any:
    """A `KitchenParallelEnv` (PettingZoo)."""
    return _module("parallel").KitchenParallelEnv(**kwargs)


def make_single(**kwargs: Any) -> Any:
    """A `KitchenGymEnv` (Gymnasium)."""
    return _module("single").KitchenGymEnv(**kwargs)


def __getattr__(name: str) -> Any:
    if name in _CLASSES:
        return getattr(_module(_CLASSES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@hookimpl
def register_envs(register: Register) -> None:
    register("parallel", make_parallel)
    register("single", make_single)
