"""The built-in prompt sets: the folder `prompts/` on disk, the package `hrtml_prompts` when
installed; data, and the hook that registers them.

``default/`` (after HRT-ML's prompts) and ``small/`` (compact, for local models under
about 1B parameters: the ``local`` backend's default) are folders of text files. The format, the loader and the resolution of
``--prompts`` are in the core, :mod:`hrtml_core.reasoning.prompts` (see ``docs/llm.md``);
this package only registers them through ``register_prompt_sets``.
"""

from __future__ import annotations

from pathlib import Path

from hrtml_core.hookspecs import Register, hookimpl
from hrtml_core.reasoning.prompts import DEFAULT_SET, PromptSet, load_prompt_set

HERE = Path(__file__).resolve().parent
DEFAULT_SET_DIR = HERE / "default"
SMALL_SET = "small"
SMALL_SET_DIR = HERE / SMALL_SET

_loaded: dict[str, PromptSet] = {}


def _built_in(name: str, folder: Path) -> PromptSet:
    if name not in _loaded:
        _loaded[name] = load_prompt_set(folder, name=name)
    return _loaded[name]


def default_prompt_set() -> PromptSet:
    """The default set, loaded (and validated) once per process."""
    return _built_in(DEFAULT_SET, DEFAULT_SET_DIR)


def small_prompt_set() -> PromptSet:
    """The compact set for small local models, loaded once per process."""
    return _built_in(SMALL_SET, SMALL_SET_DIR)


@hookimpl
def register_prompt_sets(register: Register) -> None:
    register(DEFAULT_SET, default_prompt_set)
    register(SMALL_SET, small_prompt_set)


__all__ = ["DEFAULT_SET_DIR", "SMALL_SET", "SMALL_SET_DIR", "default_prompt_set",
           "register_prompt_sets", "small_prompt_set"]
