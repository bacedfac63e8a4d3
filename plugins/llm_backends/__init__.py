"""Built-in reasoning backends: `rules` (no model), `local` (llama.cpp), `local+rules` (rules
first, the local model where they are unsure), `litellm`, `replay`, and `degraded` (any of
them made slow and fallible, for offline evaluation).

Each factory imports its module only when the backend is built, so a missing extra
(llama-cpp-python, litellm) or module fails only for the backend that needs it, with a
message naming what to install. Each registration also claims its ``--llm`` values
(``hrtml_core.reasoning.backend.BackendClaims``; see docs/llm.md).
"""

from __future__ import annotations

import os
from typing import Any

from hrtml_core.hookspecs import Register, hookimpl


def _local(*args: Any, **kwargs: Any) -> Any:
    """``local``: ``LocalBackend(model_path=None, threads=None (auto), n_ctx=6144, ...)``."""
    from hrtml_plugins.llm_backends.local import LocalBackend

    return LocalBackend(*args, **kwargs)


def _local_available() -> bool:
    """Whether llama_cpp and the bundled model are installed (nothing is imported)."""
    from hrtml_plugins.llm_backends.local import local_available

    return local_available()


def _local_reason(path: str | None) -> str:
    return "llama.cpp, " + ("GGUF file" if path else "bundled SmolLM2-135M-Instruct")


def _routed(*args: Any, **kwargs: Any) -> Any:
    """``local+rules``: ``RoutedBackend`` over ``LocalBackend(model_path, ...)``."""
    from hrtml_plugins.llm_backends.routed import routed_local

    return routed_local(*args, **kwargs)


def _routed_reason(path: str | None) -> str:
    return "rules where they read the message confidently, else " + _local_reason(path)


def _is_model_string(value: str) -> bool:
    """litellm's model strings: ``provider/model`` (``openai/gpt-4o``, ``ollama/llama3.1``),
    or, with ``HRTML_LLM_BASE_URL`` set, a bare model name the OpenAI-compatible server
    there serves (``qwen2.5-7b-instruct``; registered backends are matched first)."""
    if "/" in value:
        return True
    bare = bool(value) and ":" not in value and not any(c.isspace() for c in value)
    return bare and bool(os.environ.get("HRTML_LLM_BASE_URL", "").strip())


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


def _degraded(*args: Any, **kwargs: Any) -> Any:
    """``degraded``: ``DegradedBackend("INNER?k=v&...")``, latency and errors over a backend."""
    from hrtml_plugins.llm_backends.degraded import DegradedBackend

    return DegradedBackend(*args, **kwargs)


def _degraded_reason(arg: str | None) -> str:
    return f"{(arg or 'rules').partition('?')[0] or 'rules'} made slow and fallible"


@hookimpl
def register_llm_backends(register: Register) -> None:
    from hrtml_plugins.llm_backends.rules.backend import RulesBackend  # light: no model

    register("rules", RulesBackend, prefixes=("rules",), arg="none", describe="no model",
             forms=("rules",))
    register("local", _local, prefixes=("local",), arg="optional", describe=_local_reason,
             missing="local: give a model file after the colon (local:/path/model.gguf), "
                     "or plain 'local'",
             forms=("local", "local:PATH.gguf"), available=_local_available)
    register("local+rules", _routed, prefixes=("local+rules",), arg="optional",
             describe=_routed_reason,
             missing="local+rules: give a model file after the colon "
                     "(local+rules:/path/model.gguf), or plain 'local+rules'",
             forms=("local+rules", "local+rules:PATH.gguf"), available=_local_available)
    register("replay", _replay, prefixes=("replay",), arg="required",
             describe="answers replayed from a trial database",
             missing="replay needs the trial database: replay:PATH.db", forms=("replay:DB",))
    register("litellm", _litellm, prefixes=("litellm",), arg="required", describe="litellm",
             missing="litellm needs a model: litellm:MODEL or PROVIDER/MODEL",
             matches=_is_model_string,
             forms=("PROVIDER/MODEL (litellm, e.g. openai/gpt-4o, ollama/llama3.1)",))
    register("degraded", _degraded, prefixes=("degraded",), arg="optional",
             describe=_degraded_reason,
             missing="degraded: name the inner backend after the colon "
                     "(degraded:rules?latency=2.5), or plain 'degraded'",
             forms=("degraded:INNER?k=v&... (latency, misread, bad_advice, wrong_assign)",))
