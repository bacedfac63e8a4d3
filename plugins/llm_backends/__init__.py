"""Built-in reasoning backends: `rules` (no model), `local` (llama.cpp), `litellm`, `replay`.

Each factory imports its module only when the backend is built, so a missing extra
(llama-cpp-python, litellm) or module fails only for the backend that needs it, with a
message naming what to install.
"""

from __future__ import annotations

from typing import Any

from hrtml_core.hookspecs import Register, hookimpl


def _local(*args: Any, **kwargs: Any) -> Any:
    """``local``: ``LocalBackend(model_path=None, threads=2, n_ctx=4096, ...)``."""
    from hrtml_plugins.llm_backends.local import LocalBackend

    return LocalBackend(*args, **kwargs)


def _local_available() -> bool:
    """Whether llama_cpp and the bundled model are installed (nothing is imported)."""
    from hrtml_plugins.llm_backends.local import local_available

    return local_available()


_local.available = _local_available  # type: ignore[attr-defined]  # read by --llm auto


def _litellm(*args: Any, **kwargs: Any) -> Any:
    """``litellm``: ``LitellmBackend(model, ...)`` for hosted models ("openai/gpt-4o", ...)."""
    from hrtml_core.errors import HrtmlError

    try:
        from hrtml_plugins.llm_backends.litellm_backend import LitellmBackend
    except ImportError as exc:
        raise HrtmlError(f"the litellm backend is not available ({exc}); install the extra: "
                         "pip install 'hrtml[openai]'") from exc
    return LitellmBackend(*args, **kwargs)


def _replay(*args: Any, **kwargs: Any) -> Any:
    """``replay``: ``ReplayBackend(db, ...)`` answers from the calls stored in a trial store."""
    from hrtml_core.errors import HrtmlError

    try:
        from hrtml_plugins.llm_backends.replay import ReplayBackend
    except ImportError as exc:
        raise HrtmlError(f"the replay backend is not available ({exc})") from exc
    return ReplayBackend(*args, **kwargs)


@hookimpl
def register_llm_backends(register: Register) -> None:
    from hrtml_plugins.llm_backends.rules.backend import RulesBackend  # light: no model

    register("rules", RulesBackend)
    register("local", _local)
    register("litellm", _litellm)
    register("replay", _replay)
