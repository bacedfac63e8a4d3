"""The built-in prompt set: the folder `prompts/` on disk, the package `hrtml_prompts` when
installed; data, and the hook that registers it.

The set lives in ``default/`` as text files. The format, the loader and the resolution of
``--prompts`` are in the core, :mod:`hrtml_core.reasoning.prompts` (see ``docs/llm.md``);
this package only registers ``default`` through ``register_prompt_sets``.
"""

from __future__ import annotations

from pathlib import Path

from hrtml_core.hookspecs import Register, hookimpl
from hrtml_core.reasoning.prompts import DEFAULT_SET, PromptSet, load_prompt_set

DEFAULT_SET_DIR = Path(__file__).resolve().parent / "default"

_default: PromptSet | None = None


def default_prompt_set() -> PromptSet:
    """The built-in set, loaded (and validated) once per process."""
    global _default
    if _default is None:
        _default = load_prompt_set(DEFAULT_SET_DIR, name=DEFAULT_SET)
    return _default


@hookimpl
def register_prompt_sets(register: Register) -> None:
    register(DEFAULT_SET, default_prompt_set)


__all__ = ["DEFAULT_SET_DIR", "default_prompt_set", "register_prompt_sets"]
