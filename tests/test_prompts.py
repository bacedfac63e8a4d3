"""Prompt sets: the default set renders every kind, broken sets are refused naming the file,
and sets come from a folder (--prompts DIR), the registry, or a third-party plugin."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from helpers import built_in_pm
from hrtml_plugins.llm_backends.rules.backend import RulesBackend
from hrtml_prompts import DEFAULT_SET_DIR, default_prompt_set
from typer.testing import CliRunner

from hrtml_core import cli
from hrtml_core.framework.humans import ScriptedHuman
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.hookspecs import Register, hookimpl
from hrtml_core.plugins import PluginError, get_plugin_manager
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.context import build_context
from hrtml_core.reasoning.prompts import (
    TEMPLATE_NAMES,
    VARIABLES,
    PromptSet,
    PromptSetError,
    compact_schema,
    context_variables,
    load_prompt_set,
    make_renderer,
    resolve_prompt_set,
    template_name,
)
from hrtml_core.reasoning.requests import RESPONSE_MODELS, RequestKind
from hrtml_core.reasoning.samples import sample_situation

LAYOUTS = ["easy", "medium", "hard", "cramped_room", "counter_circuit", "forced_coordination"]
runner = CliRunner()


def copy_default(tmp_path: Path) -> Path:
    target = tmp_path / "myset"
    shutil.copytree(DEFAULT_SET_DIR, target)
    return target


# --- the default set ------------------------------------------------------------------------

def test_default_set_is_registered_and_complete(pm) -> None:
    assert "default" in pm.registry("prompt_set")
    ps = resolve_prompt_set("default", pm)
    assert isinstance(ps, PromptSet) and sorted(ps.templates) == sorted(TEMPLATE_NAMES)
    assert ps is default_prompt_set() and resolve_prompt_set(None, pm) is ps


def test_every_template_variable_is_defined() -> None:
    ps = default_prompt_set()
    known = set(VARIABLES) | set(ps.partials)
    for name, template in ps.templates.items():
        assert template.identifiers <= known, (name, template.identifiers - known)
    # every documented variable really is provided for every kind
    context = build_context(RequestKind.ASSIGN, sample_situation(RequestKind.ASSIGN))
    for kind in RequestKind:
        assert set(context_variables(kind, context)) == set(VARIABLES)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("kind", list(RequestKind))
def test_every_kind_renders_on_the_layouts(kind: RequestKind, layout: str) -> None:
    ps = default_prompt_set()
    for query_type in (1, 2, 3) if kind == RequestKind.REVISE else (1,):
        situation = sample_situation(kind, layout, query_type)
        context = build_context(kind, situation)
        messages = ps.render(kind, context)
        assert [m["role"] for m in messages] == ["system", "user"]
        text = "\n".join(m["content"] for m in messages)
        assert compact_schema(RESPONSE_MODELS[kind]) in text
        assert "$" not in text.replace(compact_schema(RESPONSE_MODELS[kind]), "")
        assert all(m["content"].strip() for m in messages)
        if kind in (RequestKind.GENERATE_GRAPH, RequestKind.REVISE, RequestKind.SUGGEST):
            assert context.kitchen.positions[0] in text  # the kitchen, with position ids
        if kind != RequestKind.GENERATE_GRAPH:
            assert "Subtask graph for" in text  # the current graph
        if kind in (RequestKind.CLASSIFY, RequestKind.REVISE):
            assert situation.message in text
        if kind == RequestKind.JUDGE:
            assert "picked onion" in text


def test_revise_template_follows_the_query_type() -> None:
    assert [template_name(RequestKind.REVISE, q) for q in (1, 2, 3, None, 0)] == [
        "revise_graph_1", "revise_graph_2", "revise_graph_3", "revise_graph_1", "revise_graph_1"]
    ps = default_prompt_set()
    texts = {q: ps.render(RequestKind.REVISE, build_context(
        RequestKind.REVISE, sample_situation(RequestKind.REVISE, "easy", q)))[1]["content"]
        for q in (1, 2, 3)}
    assert "handoff" in texts[1] and '"notes"' in texts[2] and "emergency" in texts[3]
    assert len(set(texts.values())) == 3


def test_schema_is_compact_but_complete() -> None:
    for model in RESPONSE_MODELS.values():
        text = compact_schema(model)
        assert '"title"' not in text and ": " not in text.split('"description"')[0]
        full = model.model_json_schema()
        assert set(json.loads(text).get("properties", {})) == set(full.get("properties", {}))


def test_reasoner_with_renderer_sends_rendered_messages(pm) -> None:
    seen = []

    class Spy(RulesBackend):
        def complete(self, request):
            seen.append(request.messages)
            return super().complete(request)

    reasoner = Reasoner(Spy(), render=make_renderer("default", pm))
    reasoner.call(RequestKind.ASSIGN, sample_situation(RequestKind.ASSIGN))
    assert seen and seen[0][0]["role"] == "system" and "robot_subtask" in seen[0][1]["content"]


# --- broken sets ----------------------------------------------------------------------------

def test_missing_template_names_the_file(tmp_path: Path) -> None:
    d = copy_default(tmp_path)
    (d / "assign.txt").unlink()
    with pytest.raises(PromptSetError) as info:
        load_prompt_set(d)
    assert str(d / "assign.txt") in str(info.value) and "missing template" in str(info.value)


def test_unknown_template_names_the_file(tmp_path: Path) -> None:
    d = copy_default(tmp_path)
    (d / "asign.txt").write_text("[user]\nhello\n", encoding="utf-8")
    with pytest.raises(PromptSetError) as info:
        load_prompt_set(d)
    assert str(d / "asign.txt") in str(info.value) and "unknown template 'asign'" in str(
        info.value)


def test_undefined_variable_names_file_and_line(tmp_path: Path) -> None:
    d = copy_default(tmp_path)
    path = d / "judge_status.txt"
    lines = path.read_text(encoding="utf-8").splitlines()
    lines.insert(3, "Before: $previous_state")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(PromptSetError) as info:
        load_prompt_set(d)
    assert f"{path}:4: undefined variable $previous_state" in str(info.value)


def test_undefined_variable_in_a_partial_and_other_mistakes(tmp_path: Path) -> None:
    d = copy_default(tmp_path)
    (d / "_kitchen.txt").write_text("Recipe: ${recipes}\n", encoding="utf-8")
    (d / "assign.txt").write_text("[sytem]\nYou hand out work.\n[user]\nCost: 5$ each\n",
                                  encoding="utf-8")
    with pytest.raises(PromptSetError) as info:
        load_prompt_set(d)
    problems = info.value.problems
    assert any(p.startswith(f"{d / '_kitchen.txt'}:1: undefined variable $recipes")
               for p in problems)
    assert any(p.startswith(f"{d / 'assign.txt'}:1: unknown section [sytem]") for p in problems)
    assert any(p.startswith(f"{d / 'assign.txt'}:4: stray '$'") for p in problems)


def test_not_a_folder_is_an_error(tmp_path: Path, pm) -> None:
    with pytest.raises(PromptSetError, match="not a folder"):
        load_prompt_set(tmp_path / "nope")
    with pytest.raises(PluginError, match="unknown prompt set 'nope'.*default"):
        resolve_prompt_set("nope", pm)


# --- --prompts DIR, third-party sets --------------------------------------------------------

def marked_set(tmp_path: Path) -> Path:
    """A copy of the default set whose system prompts all start with MARKER-7."""
    d = copy_default(tmp_path)
    for path in d.glob("[a-z]*.txt"):
        path.write_text(path.read_text(encoding="utf-8").replace(
            "[system]\n", "[system]\nMARKER-7 ", 1), encoding="utf-8")
    return d


def test_session_uses_the_prompt_folder(tmp_path: Path, pm) -> None:
    d = marked_set(tmp_path)
    seen: list[str] = []

    class Spy(RulesBackend):
        inline = True
        name = "spy"

        def complete(self, request):
            seen.extend(m["content"] for m in request.messages)
            return super().complete(request)

    # building the session asks for the first graph, rendered from the folder's prompts
    Session(SessionConfig(layout="easy", prompts=str(d)), ScriptedHuman(), pm=built_in_pm(),
            backend=Spy()).start()
    assert seen and "MARKER-7" in seen[0]


def test_cli_prompts_show(tmp_path: Path) -> None:
    app = cli.make_app()
    result = runner.invoke(app, ["prompts", "show", "assign", "--layout", "medium"])
    assert result.exit_code == 0, result.output
    out = result.output
    assert "----- system -----" in out and "----- user -----" in out
    assert "assign.txt" in out and "robot_subtask" in out and "Subtask graph for" in out
    result = runner.invoke(app, ["prompts", "show", "revise_graph_3", "--json"])
    assert result.exit_code == 0, result.output
    messages = json.loads(result.output)
    assert "Move out of my way" in messages[1]["content"]
    result = runner.invoke(app, ["prompts", "show", "assign", "--prompts", str(marked_set(
        tmp_path))])
    assert result.exit_code == 0 and "MARKER-7" in result.output
    result = runner.invoke(app, ["prompts", "show", "nonsense"])
    assert result.exit_code != 0


def test_cli_prompts_check_and_list(tmp_path: Path) -> None:
    app = cli.make_app()
    result = runner.invoke(app, ["prompts", "check", str(DEFAULT_SET_DIR)])
    assert result.exit_code == 0 and "8 templates" in result.output
    result = runner.invoke(app, ["prompts", "list"])
    assert result.exit_code == 0 and "default" in result.output


class ThirdPartySet:
    """A plugin shipping its own set (here: a copy of the default with one change)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    @hookimpl
    def register_prompt_sets(self, register: Register) -> None:
        register("terse", lambda: load_prompt_set(self.folder, name="terse"))


def test_third_party_prompt_set_is_used_by_name(tmp_path: Path) -> None:
    pm = get_plugin_manager(load_entry_points=False)
    pm.register(ThirdPartySet(marked_set(tmp_path)), name="terse-plugin", origin="terse 1.0")
    assert pm.registry("prompt_set").names() == ["default", "small", "terse"]
    ps = resolve_prompt_set("terse", pm)
    assert ps.name == "terse"
    context = build_context(RequestKind.ASSIGN, sample_situation(RequestKind.ASSIGN))
    assert "MARKER-7" in make_renderer(ps)(RequestKind.ASSIGN, context)[0]["content"]
