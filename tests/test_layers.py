"""The layers point down only; the core never imports a plugin; optional libraries stay
inside the module that owns them; the CLI package has no cycles.

Every module's imports are read from its source (function bodies included), so a lazy
import that goes up is caught as well as a top-level one.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "hrtml_core"
CLI = CORE / "cli"

LAYERS: dict[str, int] = {
    # the base every layer may use: errors, the plugin manager and its hook specs
    "hrtml_core": 0, "hrtml_core.errors": 0, "hrtml_core.hookspecs": 0,
    "hrtml_core.plugins": 0, "hrtml_core.text": 0,
    "hrtml_core.kitchen": 1, "hrtml_core.layouts": 1, "hrtml_core.compat": 1,
    "hrtml_core.planning": 2, "hrtml_core.testing": 2,
    "hrtml_core.graph": 3,
    "hrtml_core.reasoning": 4,
    "hrtml_core.framework": 5,
    "hrtml_core.store": 6,
    "hrtml_core.evaluation": 7, "hrtml_core.report": 7, "hrtml_core.report_study": 7,
    "hrtml_core.web": 7,
    "hrtml_core.cli": 8,
}
"""kitchen < planning < graph < reasoning < framework < store < evaluation, report, web < cli.

The store sits below the other readers of trials (they query it); evaluation, report and
web sit beside each other and may use one another."""

OPTIONAL: dict[str, tuple[str, ...]] = {
    "llama_cpp": ("plugins/llm_backends/local.py",),
    "litellm": ("plugins/llm_backends/litellm_backend.py",),
    "matplotlib": ("hrtml_core/report.py", "hrtml_core/report_study.py"),
    "fastapi": ("hrtml_core/web/server.py",),
    "starlette": ("hrtml_core/web/server.py",),
    "uvicorn": ("hrtml_core/web/server.py",),
    "websockets": (),
    "playwright": (),
    "ray": ("plugins/executors/ray_executor.py",),
    "pettingzoo": ("plugins/envs/parallel.py",),
    "gymnasium": ("plugins/envs/parallel.py", "plugins/envs/single.py"),
}
"""Optional library -> the modules allowed to import it at their top level (imports inside
functions are how every other module reaches them)."""


def python_files(*folders: Path) -> list[Path]:
    return sorted(p for folder in folders for p in folder.rglob("*.py")
                  if "__pycache__" not in p.parts)


def module_name(path: Path) -> str:
    if not path.is_relative_to(ROOT):
        return path.stem
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    parts[0] = {"plugins": "hrtml_plugins", "prompts": "hrtml_prompts"}.get(parts[0], parts[0])
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path, top_level_only: bool = False) -> set[str]:
    """The modules `path` imports (relative imports resolved), at any depth or top level."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    nodes = tree.body if top_level_only else ast.walk(tree)
    names: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*package[:len(package) - node.level + 1], *filter(None, [base])])
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return names


def _is_module(name: str) -> bool:
    """Whether a dotted core name is a module or package on disk (not a name in one)."""
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def layer_of(name: str) -> int | None:
    """The layer of a core module (its longest known prefix), None when it has none.

    `hrtml_core.X` where X is not a module is a name defined in the package itself."""
    parts = name.split(".")
    while len(parts) > 1 and not _is_module(".".join(parts)):
        parts.pop()  # `from hrtml_core.kitchen import Layout` -> hrtml_core.kitchen
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in LAYERS and (n > 1 or len(parts) == 1):
            return LAYERS[prefix]
    return None


def test_every_core_module_has_a_layer() -> None:
    for path in python_files(CORE):
        assert layer_of(module_name(path)) is not None, f"{path}: add its package to LAYERS"


def violations(path: Path, mine: int) -> list[str]:
    """What `path`, a module of layer `mine`, imports that it may not."""
    found = []
    for name in sorted(imports(path)):
        top = name.split(".")[0]
        if top in ("hrtml_plugins", "hrtml_prompts"):
            found.append(f"{path} imports {name}: the core loads plugins by name through "
                         "the plugin manager")
        elif top == "hrtml_core":
            theirs = layer_of(name)
            if theirs is None or theirs > mine:
                found.append(f"{path} (layer {mine}) imports {name} (layer {theirs}): "
                             "an edge that goes up")
    return found


@pytest.mark.parametrize("path", python_files(CORE), ids=lambda p: str(p.relative_to(ROOT)))
def test_core_imports_point_down_and_never_into_plugins(path: Path) -> None:
    assert violations(path, layer_of(module_name(path))) == []


@pytest.mark.parametrize("path", python_files(CORE, ROOT / "plugins", ROOT / "prompts"),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_optional_libraries_stay_inside_their_owners(path: Path) -> None:
    rel = str(path.relative_to(ROOT))
    for name in imports(path, top_level_only=True):
        top = name.split(".")[0]
        if top in OPTIONAL:
            assert rel in OPTIONAL[top], \
                f"{rel} imports {top} at its top level; import it inside the function " \
                f"that needs it (owners: {', '.join(OPTIONAL[top]) or 'none'})"


def test_plugins_import_the_core_but_not_the_cli() -> None:
    for path in python_files(ROOT / "plugins", ROOT / "prompts"):
        for name in imports(path):
            assert not name.startswith("hrtml_core.cli"), f"{path} imports {name}"


def test_cli_modules_import_only_common_from_the_package() -> None:
    modules = {p.stem for p in CLI.glob("*.py")} - {"__init__", "__main__"}
    assert {"common", "plugins", "chat", "layouts", "llm", "prompts", "eval", "web"} <= modules
    for name in modules:
        from_cli = {n for n in imports(CLI / f"{name}.py")
                    if n == "hrtml_core.cli" or n.startswith("hrtml_core.cli.")}
        if name == "common":
            assert not from_cli
        else:
            assert all(n.startswith("hrtml_core.cli.common") for n in from_cli), (name, from_cli)


def test_the_checker_catches_an_upward_edge(tmp_path: Path) -> None:
    """The rules above can fail: a kitchen module importing the framework is an upward edge."""
    assert layer_of("hrtml_core.kitchen.rules") == 1
    assert layer_of("hrtml_core.framework.session") == 5
    assert layer_of("hrtml_core.plugins") == 0 and layer_of("hrtml_core.cli.eval") == 8
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from hrtml_core.framework.session import Session\n"
                   "from hrtml_plugins.planners.astar import AStarPlanner\n")
    found = violations(bad, layer_of("hrtml_core.kitchen.rules"))
    assert any("framework.session" in f and "goes up" in f for f in found)
    assert any("hrtml_plugins.planners" in f and "plugin manager" in f for f in found)
