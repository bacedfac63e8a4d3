"""Built-in reasoning backends: `rules` (no model)."""

from __future__ import annotations

from hrtml_core.hookspecs import Register, hookimpl


@hookimpl
def register_llm_backends(register: Register) -> None:
    from hrtml_plugins.llm_backends.rules.backend import RulesBackend

    register("rules", RulesBackend)
