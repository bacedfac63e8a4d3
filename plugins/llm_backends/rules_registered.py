"""The `rules` backend as registered: `RulesBackend` with the protocol's defaults.

`RulesBackend` (rules/backend.py) answers; `Backend` adds what the protocol declares
and the rules backend has nothing to do for (`check_ready`, `close`).
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.reasoning.backend import Backend


class Rules(RulesBackend, Backend):
    """Model-free reasoning (see `RulesBackend`), ready once built, nothing to release."""


__all__ = ["Rules"]
