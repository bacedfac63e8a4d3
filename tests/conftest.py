"""Shared fixtures. hrtml has no process-wide plugin manager: tests build their own."""

from __future__ import annotations

import pytest

from hrtml_core.plugins import HrtmlPluginManager, get_plugin_manager


@pytest.fixture
def pm() -> HrtmlPluginManager:
    """A plugin manager with the built-ins only (installed plugins are not loaded)."""
    return get_plugin_manager(load_entry_points=False)
