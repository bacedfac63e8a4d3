"""Import rules: the core never imports hrtml_prompts; the CLI package has no cycles."""

from __future__ import annotations

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[1] / "hrtml_core"
CLI = CORE / "cli"
PLUGIN_IMPORTS_PENDING = {"evaluation.py"}
"""Core modules that still import a plugin module (hrtml_plugins.humans.sample_population)."""


def imported(path: Path) -> set[str]:
    """Every module ``path`` imports, at any depth (function bodies included)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def test_the_core_never_imports_prompts_or_plugins() -> None:
    for path in CORE.rglob("*.py"):
        names = imported(path)
        assert not any(n.split(".")[0] == "hrtml_prompts" for n in names), path
        if path.name not in PLUGIN_IMPORTS_PENDING:
            assert not any(n.split(".")[0] == "hrtml_plugins" for n in names), path


def test_cli_modules_import_only_common_from_the_package() -> None:
    modules = {p.stem for p in CLI.glob("*.py")} - {"__init__", "__main__"}
    assert {"common", "plugins", "chat", "layouts", "llm", "prompts", "eval"} <= modules
    for name in modules:
        from_cli = {n for n in imported(CLI / f"{name}.py")
                    if n == "hrtml_core.cli" or n.startswith("hrtml_core.cli.")}
        if name == "common":
            assert not from_cli
        else:
            assert all(n.startswith("hrtml_core.cli.common") for n in from_cli), (name, from_cli)
