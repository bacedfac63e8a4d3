"""Prompt sets for the LLM backends (package `hrtml_prompts`), and the default set.

The default set lives in ``default/`` as text files; see :mod:`hrtml_prompts.loader` (and
``docs/llm.md``) for the format. Sets are registered by name through the
``register_prompt_sets`` hook, whose factories return a :class:`PromptSet`; a folder can be
used directly (``--prompts DIR``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from hrtml_prompts.loader import (
    TEMPLATE_NAMES,
    VARIABLES,
    PromptSet,
    PromptSetError,
    compact_schema,
    context_variables,
    load_prompt_set,
    template_name,
)

from hrtml_core.hookspecs import Register, hookimpl

if TYPE_CHECKING:
    from hrtml_core.plugins import HrtmlPluginManager
    from hrtml_core.reasoning.caller import Renderer

DEFAULT_SET_DIR = Path(__file__).resolve().parent / "default"

_default: PromptSet | None = None


def default_prompt_set() -> PromptSet:
    """The built-in set, loaded (and validated) once per process."""
    global _default
    if _default is None:
        _default = load_prompt_set(DEFAULT_SET_DIR, name="default")
    return _default


@hookimpl
def register_prompt_sets(register: Register) -> None:
    register("default", default_prompt_set)


def resolve_prompt_set(spec: str | Path | None = None,
                       pm: HrtmlPluginManager | None = None) -> PromptSet:
    """A prompt set by registered name, or from a folder (anything that is a directory).

    ``None`` or ``""`` gives the default set. An unknown name that is not a folder is an
    error listing the registered names.
    """
    if spec is None or spec == "":
        return default_prompt_set()
    if isinstance(spec, Path) or Path(spec).is_dir():
        return load_prompt_set(spec)
    from hrtml_core.plugins import PluginError, registry

    reg = registry("prompt_set", pm)
    if spec in reg:
        built = reg.get(spec)()
        if not isinstance(built, PromptSet):
            raise PromptSetError([(f"prompt set {spec!r} is not a PromptSet (got "
                                   f"{type(built).__name__}); build it with load_prompt_set")])
        return built
    if "/" in str(spec) or str(spec).startswith("."):
        raise PromptSetError([f"{spec}: no such folder"])
    raise PluginError(f"unknown prompt set {spec!r}: not a folder, and the registered sets are "
                      + (", ".join(reg.names()) or "(none)"))


def make_renderer(prompt_set: PromptSet | str | Path | None = None) -> Renderer:
    """The `render(kind, context) -> messages` function a `Reasoner` takes."""
    ps = prompt_set if isinstance(prompt_set, PromptSet) else resolve_prompt_set(prompt_set)
    return ps.render


__all__ = [
    "DEFAULT_SET_DIR",
    "TEMPLATE_NAMES",
    "VARIABLES",
    "PromptSet",
    "PromptSetError",
    "compact_schema",
    "context_variables",
    "default_prompt_set",
    "load_prompt_set",
    "make_renderer",
    "register_prompt_sets",
    "resolve_prompt_set",
    "template_name",
]
