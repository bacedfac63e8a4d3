"""The plugin system end to end, with a real third-party distribution (tests/plugin_dist).

The example distribution is pip-installed into a temporary directory put on ``sys.path``
(and ``PYTHONPATH`` for subprocesses) rather than into the shared virtualenv, so other test
runs using the same environment never see it appear or disappear, and a crashed run leaves
nothing behind. Entry points are discovered exactly as for a site-packages install.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import types
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

import hrtml_core
from hrtml_core import cli, plugins
from hrtml_core.errors import HrtmlError
from hrtml_core.hookspecs import hookimpl
from hrtml_core.plugins import PluginError, PluginWarning, get_plugin_manager

DIST_SRC = Path(__file__).parent / "plugin_dist"
EXAMPLE_ORIGIN = "hrtml-example-plugin 0.0.1"
runner = CliRunner()


def _can_build_offline() -> bool:
    """setuptools builds wheels by itself from 70.1; before that it needs `wheel`."""
    try:
        importlib.import_module("wheel")
        return True
    except ImportError:
        pass
    version = importlib.metadata.version("setuptools").split(".")
    return tuple(int(p) for p in version[:2] if p.isdigit()) >= (70, 1)


@pytest.fixture(scope="module")
def example_site(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Install hrtml-example-plugin with pip, make it importable, remove it afterwards."""
    root = tmp_path_factory.mktemp("example-plugin")
    src, site = root / "src", root / "site"
    shutil.copytree(DIST_SRC, src)  # build outside the work tree (no build/ or egg-info)
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site)]
    if _can_build_offline():
        cmd.append("--no-build-isolation")
    done = subprocess.run([*cmd, str(src)], check=False, capture_output=True, text=True)
    assert done.returncode == 0, f"pip install failed:\n{done.stdout}\n{done.stderr}"
    sys.path.insert(0, str(site))
    importlib.invalidate_caches()
    yield site
    sys.path.remove(str(site))
    for name in [m for m in sys.modules if m.split(".")[0] == "hrtml_example_plugin"]:
        del sys.modules[name]
    importlib.invalidate_caches()


@pytest.fixture
def pm(example_site: Path) -> plugins.HrtmlPluginManager:
    with pytest.warns(PluginWarning, match="broken"):
        return get_plugin_manager()


def _env(site: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    return env


def _run_cli(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "hrtml_core.cli", *args], check=False,
                          capture_output=True, text=True, env=_env(site), timeout=60)


EXAMPLE_ROW = {"kind": "planner", "name": "example-straight", "origin": EXAMPLE_ORIGIN}


# --- the example distribution ---------------------------------------------------------------

def test_plugins_json_lists_example_plugin(pm: plugins.HrtmlPluginManager) -> None:
    result = runner.invoke(cli.make_app(), ["plugins", "--json"], obj=pm)
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert EXAMPLE_ROW in rows
    assert all(set(row) == {"kind", "name", "origin"} for row in rows)


def test_plugins_table_lists_example_plugin(pm: plugins.HrtmlPluginManager) -> None:
    result = runner.invoke(cli.make_app(), ["plugins"], obj=pm, env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "example-straight" in result.stdout and EXAMPLE_ORIGIN in result.stdout


def test_subprocess_plugins_json_survives_broken_plugin(example_site: Path) -> None:
    done = _run_cli(example_site, "plugins", "--json")
    assert done.returncode == 0, done.stderr
    assert EXAMPLE_ROW in json.loads(done.stdout)
    warning = [line for line in done.stderr.splitlines() if "'broken'" in line]
    assert len(warning) == 1 and warning[0].startswith("warning: ")
    assert "ImportError" in warning[0] and "Traceback" not in done.stderr


def test_origin_comes_from_distribution_metadata(pm: plugins.HrtmlPluginManager) -> None:
    [entry] = [e for e in pm.registry("planner").entries() if e.name == "example-straight"]
    assert entry.origin == EXAMPLE_ORIGIN
    assert entry.plugin == "example"
    assert pm.origin("hrtml_plugins.planners") == plugins.BUILT_IN


def test_example_planner_is_usable_through_registry(pm: plugins.HrtmlPluginManager) -> None:
    planner = pm.registry("planner").get("example-straight")()
    assert planner.name == "example-straight"
    assert planner.plan(None, (1, 1), (0, -1), 0) is None
    assert planner.plan(None, (1, 1), (0, -1), 0, avoid=(2, 1)) is None
    from hrtml_core.planning.protocol import Planner

    assert isinstance(planner, Planner)


def test_broken_plugin_warns_and_is_skipped(example_site: Path) -> None:
    with pytest.warns(PluginWarning) as record:
        pm = get_plugin_manager()
    messages = [str(w.message) for w in record if issubclass(w.category, PluginWarning)]
    [msg] = [m for m in messages if "'broken'" in m]
    assert EXAMPLE_ORIGIN in msg and "hrtml_example_plugin.broken" in msg
    assert "ImportError" in msg
    assert pm.has_plugin("example") and not pm.has_plugin("broken")


def test_without_entry_points_only_builtins(example_site: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", PluginWarning)  # nothing third-party is even imported
        pm = get_plugin_manager(load_entry_points=False)
    assert "example-straight" not in pm.registry("planner")
    assert {e.origin for e in pm.all_entries()} <= {plugins.BUILT_IN}


def test_example_command_via_register_commands(pm: plugins.HrtmlPluginManager) -> None:
    app = cli.make_app()
    cli.add_plugin_commands(app, pm)
    cli.add_plugin_commands(app, pm)  # once per app: a second call must not add it twice
    result = runner.invoke(app, ["example-hello", "--name", "Ada"], obj=pm)
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == "hello, Ada, from hrtml-example-plugin"
    names = [c.name for c in app.registered_commands]
    assert names.count("example-hello") == 1


def test_example_command_via_subprocess(example_site: Path) -> None:
    done = _run_cli(example_site, "example-hello")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "hello, world, from hrtml-example-plugin"
    helped = _run_cli(example_site, "--help")
    assert helped.returncode == 0 and "example-hello" in helped.stdout


# --- registry errors ------------------------------------------------------------------------

class DuplicatePlanner:
    @hookimpl
    def register_planners(self, register: plugins.hookspecs.Register) -> None:
        register("example-straight", object)


def test_duplicate_name_names_both_origins(pm: plugins.HrtmlPluginManager) -> None:
    pm.register(DuplicatePlanner(), name="dup", origin="other-dist 9.9")
    with pytest.raises(PluginError) as info:
        pm.registry("planner")
    msg = str(info.value)
    assert "'example-straight'" in msg and EXAMPLE_ORIGIN in msg and "other-dist 9.9" in msg
    assert isinstance(info.value, HrtmlError)


def test_main_prints_one_line_and_exits_2(
    pm: plugins.HrtmlPluginManager, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    pm.register(DuplicatePlanner(), name="dup", origin="other-dist 9.9")
    monkeypatch.setattr(cli, "get_plugin_manager", lambda: pm)
    monkeypatch.setattr(cli, "app", cli.make_app())
    with pytest.raises(SystemExit) as info:
        cli.main(["plugins"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert "other-dist 9.9" in err


def test_unknown_name_lists_known_names(pm: plugins.HrtmlPluginManager) -> None:
    with pytest.raises(PluginError, match="unknown planner 'nope'") as info:
        pm.registry("planner").get("nope")
    assert "example-straight" in str(info.value)
    with pytest.raises(PluginError, match="known kinds: feedback_mode, planner"):
        pm.registry("planners")


# --- every kind hook, with in-process plugins ------------------------------------------------

class EveryKind:
    """One plugin implementing every register_<kind> hook."""

    @hookimpl
    def register_feedback_modes(self, register: plugins.hookspecs.Register) -> None:
        register("test-feedback_mode", object)

    @hookimpl
    def register_planners(self, register: plugins.hookspecs.Register) -> None:
        register("test-planner", object)

    @hookimpl
    def register_llm_backends(self, register: plugins.hookspecs.Register) -> None:
        register("test-llm_backend", object)

    @hookimpl
    def register_prompt_sets(self, register: plugins.hookspecs.Register) -> None:
        register("test-prompt_set", object)

    @hookimpl
    def register_human_models(self, register: plugins.hookspecs.Register) -> None:
        register("test-human_model", object)

    @hookimpl
    def register_envs(self, register: plugins.hookspecs.Register) -> None:
        register("test-env", object)

    @hookimpl
    def register_executors(self, register: plugins.hookspecs.Register) -> None:
        register("test-executor", object)


@pytest.mark.parametrize("kind", list(plugins.KINDS))
def test_every_kind_hook_fills_its_registry(kind: str) -> None:
    pm = get_plugin_manager(load_entry_points=False)
    before = pm.registry(kind)
    pm.register(EveryKind(), name="every", origin="every-dist 1.0")
    reg = pm.registry(kind)
    assert reg is not before  # registering a plugin drops the cached registries
    assert reg is pm.registry(kind)
    assert reg.get(f"test-{kind}") is object
    entry = next(e for e in reg.entries() if e.name == f"test-{kind}")
    assert (entry.kind, entry.origin, entry.plugin) == (kind, "every-dist 1.0", "every")
    assert f"test-{kind}" in reg.names()


class FailingPlugin:
    @hookimpl
    def register_planners(self, register: plugins.hookspecs.Register) -> None:
        register("half-registered", object)
        raise RuntimeError("boom")

    @hookimpl
    def register_commands(self, app: typer.Typer) -> None:
        raise RuntimeError("no commands today")


def test_failing_third_party_hooks_warn_and_are_skipped() -> None:
    pm = get_plugin_manager(load_entry_points=False)
    pm.register(FailingPlugin(), name="failing", origin="failing-dist 0.1")
    with pytest.warns(PluginWarning, match=r"'failing' \(failing-dist 0.1\).*boom"):
        reg = pm.registry("planner")
    assert "half-registered" not in reg
    app = cli.make_app()
    with pytest.warns(PluginWarning, match="register_commands.*no commands today"):
        cli.add_plugin_commands(app, pm)
    assert runner.invoke(app, ["--version"]).exit_code == 0


def test_bad_registrations_are_errors() -> None:
    class BadName:
        @hookimpl
        def register_planners(self, register: plugins.hookspecs.Register) -> None:
            register("", object)

    pm = get_plugin_manager(load_entry_points=False)
    pm.register(BadName(), name="bad")
    with pytest.raises(PluginError, match="non-empty"):
        pm.registry("planner")


def test_misspelt_hook_in_builtin_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    module = types.ModuleType("typo_plugin")
    module.register_planner = hookimpl(lambda register: None)  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "typo_plugin", module)
    monkeypatch.setattr(plugins, "DEFAULT_PLUGINS", ("typo_plugin",))
    with pytest.raises(PluginError, match="unknown hook.*register_planner\\b"):
        get_plugin_manager(load_entry_points=False)


# --- CLI basics ------------------------------------------------------------------------------

def test_version() -> None:
    result = runner.invoke(cli.make_app(), ["--version"])
    assert result.exit_code == 0
    assert result.stdout == f"hrtml {hrtml_core.__version__}\n" == "hrtml 0.1.0\n"


def test_no_args_shows_help() -> None:
    result = runner.invoke(cli.make_app(), [])
    assert "plugins" in result.output and "Usage" in result.output


def test_nothing_is_loaded_at_import_time() -> None:
    code = (
        "import sys, hrtml_core.cli, hrtml_core.plugins as p\n"
        "assert not hasattr(p, 'default_plugin_manager'), 'a process-wide manager'\n"
        "assert 'hrtml_plugins.planners' not in sys.modules, 'built-ins imported at import'\n"
        "heavy = {'llama_cpp', 'litellm', 'fastapi', 'matplotlib'} & set(sys.modules)\n"
        "assert not heavy, heavy\n"
    )
    done = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr


def test_third_party_feedback_mode_runs_a_session(pm: plugins.HrtmlPluginManager) -> None:
    from hrtml_core.framework.humans import ScriptedHuman
    from hrtml_core.framework.session import Session, SessionConfig

    assert "example-quiet" in pm.registry("feedback_mode").names()
    human = ScriptedHuman(messages={2: "I will get the onions"})
    session = Session(SessionConfig(layout="easy", mode="example-quiet", seconds=10), human,
                      pm=pm)
    summary = session.run()
    assert summary.status == "finished" and summary.ticks == 40
    assert [m.kind for m in human.heard] == ["reply"]  # it answered, and said nothing else


# --- one plugin manager per process ----------------------------------------------------------

def test_chat_builds_one_manager_and_loads_entry_points_once(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
) -> None:
    built: list[plugins.HrtmlPluginManager] = []
    loaded: list[plugins.HrtmlPluginManager] = []
    real_init, real_load = plugins.HrtmlPluginManager.__init__, plugins._load_entry_points

    def counting_init(self: plugins.HrtmlPluginManager) -> None:
        built.append(self)
        real_init(self)

    def counting_load(pm: plugins.HrtmlPluginManager) -> None:
        loaded.append(pm)
        real_load(pm)

    monkeypatch.setattr(plugins.HrtmlPluginManager, "__init__", counting_init)
    monkeypatch.setattr(plugins, "_load_entry_points", counting_load)
    monkeypatch.setattr(cli, "app", cli.make_app())
    with pytest.raises(SystemExit) as info:
        cli.main(["chat", "--message", "I will get the onions", "--json"])
    assert info.value.code == 0
    assert "reply" in json.loads(capsys.readouterr().out)
    assert len(built) == 1 and loaded == built


def test_there_is_no_process_wide_manager() -> None:
    assert not hasattr(plugins, "default_plugin_manager")
    assert not hasattr(plugins, "reset_default_plugin_manager")
    assert not hasattr(plugins, "registry")  # registries belong to a manager: pm.registry
    from hrtml_core.framework.humans import ScriptedHuman
    from hrtml_core.framework.session import Session, SessionConfig

    with pytest.raises(TypeError, match="pm"):
        Session(SessionConfig(), ScriptedHuman())
