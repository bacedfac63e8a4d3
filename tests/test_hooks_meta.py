"""Meta-tests: adding a hook without documenting and testing it fails here."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hrtml_core import hookspecs

ROOT = Path(__file__).resolve().parent.parent
HOOKS_DOC = ROOT / "docs" / "hooks.md"
TESTS = Path(__file__).resolve().parent


def hook_names() -> list[str]:
    """Every function in hookspecs.py marked with ``@hookspec``."""
    marker = f"{hookspecs.hookspec.project_name}_spec"
    return sorted(
        name for name, obj in vars(hookspecs).items() if callable(obj) and hasattr(obj, marker)
    )


def test_hookspecs_are_found() -> None:
    assert "register_planners" in hook_names() and "register_commands" in hook_names()


@pytest.mark.parametrize("hook", hook_names())
def test_hook_is_documented(hook: str) -> None:
    text = HOOKS_DOC.read_text(encoding="utf-8")
    headings = re.findall(r"^#{2,3} `(\w+)\(", text, re.MULTILINE)
    assert hook in headings, f"{hook} has no '## `{hook}(...)`' section in docs/hooks.md"


@pytest.mark.parametrize("hook", hook_names())
def test_hook_is_tested(hook: str) -> None:
    sources = [
        p.read_text(encoding="utf-8")
        for p in TESTS.rglob("test_*.py")
        if p.name != Path(__file__).name
    ]
    assert any(re.search(rf"\b{hook}\b", s) for s in sources), f"no test mentions {hook}"
