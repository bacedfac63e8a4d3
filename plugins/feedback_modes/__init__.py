"""Built-in feedback modes: inactive, passive, active, superactive, adaptive."""

from __future__ import annotations

from hrtml_plugins.feedback_modes.adaptive import AdaptiveMode
from hrtml_plugins.feedback_modes.basic import (
    ActiveMode,
    InactiveMode,
    PassiveMode,
    SuperactiveMode,
)

from hrtml_core.hookspecs import Register, hookimpl


@hookimpl
def register_feedback_modes(register: Register) -> None:
    for mode in (InactiveMode, PassiveMode, ActiveMode, SuperactiveMode, AdaptiveMode):
        register(mode.name, mode)
