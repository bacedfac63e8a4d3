"""The built-in trial executors: ``local`` (worker processes here) and ``ray`` (a cluster).

    executor = pm.registry("executor").get("ray")(ExecutorOptions(address="auto"))
    run_eval(plan, "sweep.db", pm=pm, executor=executor)

`hrtml eval --executor NAME` picks one. Each executor's module is imported only when it is
built, so the plugin manager stays light; ``ray_executor`` is the only module importing
Ray, so without the ``ray`` extra the plugin manager, ``hrtml --help`` and the local
executor work, and asking for ray is one error naming the extra. See docs/evaluation.md.
"""

from __future__ import annotations

from typing import Any

from hrtml_core.hookspecs import Register, hookimpl


def make_local(options: Any) -> Any:
    """A `LocalExecutor` (the process pool of `hrtml eval`)."""
    from hrtml_plugins.executors.local import LocalExecutor

    return LocalExecutor(options)


def make_ray(options: Any) -> Any:
    """A `RayExecutor`; its module, the only one importing ray, is loaded here."""
    import importlib

    from hrtml_core.errors import HrtmlError

    try:
        module = importlib.import_module("hrtml_plugins.executors.ray_executor")
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] == "ray":
            raise HrtmlError("the ray executor needs ray: pip install 'hrtml[ray]'") from None
        raise
    return module.RayExecutor(options)


@hookimpl
def register_executors(register: Register) -> None:
    register("local", make_local)
    register("ray", make_ray)


__all__ = ["make_local", "make_ray", "register_executors"]
