"""``local+rules``: what rules read confidently never reaches the model; the rest does;
every answer says who gave it. Plus the checks made before anything runs: a file that
is not a model, and a backend that cannot run, as one error in eval and llm check."""

from __future__ import annotations

import struct
import threading
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest
from hrtml_plugins.llm_backends.gguf import NotAModelError, read_gguf
from hrtml_plugins.llm_backends.routed import RoutedBackend
from hrtml_plugins.llm_backends.rules.backend import RulesBackend
from hrtml_plugins.llm_backends.rules.understand import classify
from typer.testing import CliRunner

from hrtml_core.cli import make_app
from hrtml_core.errors import HrtmlError
from hrtml_core.hookspecs import hookimpl
from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import Classification, Completion, Request, RequestKind
from hrtml_core.reasoning.samples import base_situation, sample_situation

CORPUS = tomllib.loads((Path(__file__).parent / "data" / "phrasings.toml")
                       .read_text(encoding="utf-8"))["phrasing"]


class Model(Backend):
    """A model stand-in: records what reached it, answers "preference" with a confidence."""

    name = "local:stub"

    def __init__(self, confidence: float = 0.9) -> None:
        self.asked: list[Request] = []
        self.confidence = confidence

    def complete(self, request: Request) -> Completion:
        self.asked.append(request)
        if request.kind == RequestKind.CLASSIFY:
            return Completion(answer=Classification(query_type=2), confidence=self.confidence)
        return RulesBackend().complete(request)


def _ask(backend, kind, situation):
    reasoner = Reasoner(backend, fallback=RulesBackend())
    try:
        return reasoner.call(kind, situation)
    finally:
        reasoner.close()


def test_rules_confident_messages_never_reach_the_model():
    model = Model()
    routed = RoutedBackend(model)
    base = base_situation("easy")
    sure = [e["text"] for e in CORPUS
            if "previous" not in e and classify(e["text"], replace(base, message=e["text"]))
            .query_type != 0]
    assert len(sure) > 50
    for text in sure:
        result = _ask(routed, RequestKind.CLASSIFY, replace(base, message=text))
        assert result.record.backend == "rules" and not result.record.fallback
    for kind in (RequestKind.GENERATE_GRAPH, RequestKind.ASSIGN, RequestKind.JUDGE):
        assert _ask(routed, kind, sample_situation(kind)).record.backend == "rules"
    assert model.asked == []
    assert routed.routed == {"rules": len(sure) + 3, "model": 0}


def test_unclear_messages_and_suggestions_go_to_the_model_and_say_so():
    model = Model(confidence=0.9)
    routed = RoutedBackend(model)
    unclear = replace(base_situation("easy"), message="hmm, the thing?")
    assert classify(unclear.message, unclear).query_type == 0
    result = _ask(routed, RequestKind.CLASSIFY, unclear)
    assert result.answer.query_type == 2 and result.record.backend == "local:stub"
    assert _ask(routed, RequestKind.SUGGEST, sample_situation(RequestKind.SUGGEST)
                ).record.backend == "local:stub"
    assert [r.kind for r in model.asked] == [RequestKind.CLASSIFY, RequestKind.SUGGEST]


def test_an_unsure_model_leaves_the_rules_question_standing():
    routed = RoutedBackend(Model(confidence=0.3))
    unclear = replace(base_situation("easy"), message="hmm, the thing?")
    result = _ask(routed, RequestKind.CLASSIFY, unclear)
    assert result.answer.query_type == 0 and result.answer.question
    assert result.record.backend == "rules" and routed.routed["model"] == 0


def test_revise_goes_to_the_model_only_when_rules_change_nothing():
    model = Model()
    routed = RoutedBackend(model)
    clear = sample_situation(RequestKind.REVISE, "easy", query_type=1)
    assert _ask(routed, RequestKind.REVISE, clear).record.backend == "rules"
    vague = replace(clear, message="do the thing differently", history=[])
    assert _ask(routed, RequestKind.REVISE, vague).record.backend == "local:stub"


# ---------------------------------------------------------------- up front ----

def _gguf(path: Path, shapes: list[tuple[int, ...]]) -> Path:
    """A minimal GGUF v3 header: one string metadata entry, then the tensor list."""
    def string(s: str) -> bytes:
        return struct.pack("<Q", len(s)) + s.encode()

    data = b"GGUF" + struct.pack("<IQQ", 3, len(shapes), 1)
    data += string("general.architecture") + struct.pack("<I", 8) + string("llama")
    for i, shape in enumerate(shapes):
        data += string(f"t{i}") + struct.pack("<I", len(shape))
        data += struct.pack("<" + "Q" * len(shape), *shape) + struct.pack("<IQ", 0, 0)
    path.write_bytes(data)
    return path


def test_gguf_header_gives_the_parameter_count(tmp_path):
    info = read_gguf(_gguf(tmp_path / "m.gguf", [(1000, 1000), (1000,), (10, 10, 10)]))
    assert info.parameters == 1_000_000 + 1000 + 1000 and info.small
    assert info.architecture == "llama"
    big = read_gguf(_gguf(tmp_path / "b.gguf", [(50_000, 30_000)]))
    assert not big.small


def test_not_a_model_is_an_error_naming_the_file(tmp_path):
    with pytest.raises(NotAModelError, match="not a GGUF model file"):
        read_gguf(Path(__file__).parents[1] / "README.md")
    cut = tmp_path / "cut.gguf"
    cut.write_bytes(_gguf(tmp_path / "x.gguf", [(4, 4)]).read_bytes()[:30])
    with pytest.raises(NotAModelError, match="cannot be read"):
        read_gguf(cut)


def _llama_installed() -> bool:
    from hrtml_plugins.llm_backends.local import llama_available

    return llama_available()


@pytest.mark.skipif(not _llama_installed(), reason="llama-cpp-python is not installed")
@pytest.mark.parametrize("command", [["chat", "-m", "hi"], ["llm", "check", "--json"],
                                     ["eval", "--layouts", "easy", "--modes", "passive",
                                      "--participants", "1", "--workers", "1"]])
def test_local_with_a_file_that_is_not_a_model_fails_before_anything_runs(command, tmp_path):
    db = tmp_path / "e.db"
    extra = ["--db", str(db)] if command[0] == "eval" else []
    result = CliRunner().invoke(make_app(), [*command, "--llm", "local:README.md", *extra],
                                catch_exceptions=False)
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines() == [(
        "error: README.md: not a GGUF model file (a local model is a .gguf file, e.g. from "
        "huggingface.co, quantised for llama.cpp)")]
    assert not db.exists()


class NotReady(Backend):
    name = "notready"

    def __init__(self, *args) -> None:
        pass

    def check_ready(self) -> None:
        raise HrtmlError("notready needs NOTREADY_KEY set")

    def complete(self, request: Request) -> Completion:  # pragma: no cover - never asked
        raise AssertionError("a backend that is not ready was asked")


class NotReadyPlugin:
    @hookimpl
    def register_llm_backends(self, register):
        register("notready", NotReady, prefixes=("notready",), arg="none")


@pytest.mark.parametrize("command", [["llm", "check"],
                                     ["eval", "--layouts", "easy", "--modes", "passive",
                                      "--participants", "1", "--workers", "1"]])
def test_eval_and_llm_check_check_the_backend_before_the_first_trial(command, pm, tmp_path):
    pm.register(NotReadyPlugin(), name="notready-plugin")
    db = tmp_path / "e.db"
    extra = ["--db", str(db)] if command[0] == "eval" else []
    result = CliRunner().invoke(make_app(), [*command, "--llm", "notready", *extra], obj=pm)
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == "error: notready needs NOTREADY_KEY set"
    assert not db.exists()


def test_chat_says_who_answered(pm):
    result = CliRunner().invoke(make_app(), ["chat", "--llm", "rules", "-m", "move away"],
                                obj=pm)
    assert result.exit_code == 0, result.output
    assert "answered by: classify: rules; revise: rules" in result.stdout


class Hanging(Model):
    """A model that does not answer suggestions in time (a slow local model)."""

    def __init__(self) -> None:
        super().__init__()
        self.release = threading.Event()

    def complete(self, request: Request) -> Completion:
        self.release.wait(10)
        return super().complete(request)


@pytest.mark.parametrize("kind", [RequestKind.SUGGEST, RequestKind.CLASSIFY])
def test_a_model_that_times_out_inside_the_router_is_named_in_the_fallback_row(kind):
    model = Hanging()
    routed = RoutedBackend(model)
    situation = replace(sample_situation(kind), message="hmm, maybe the thing over there?")
    reasoner = Reasoner(routed, fallback=RulesBackend(), deadlines={kind: 0.3})
    try:
        result = reasoner.call(kind, situation)
    finally:
        model.release.set()
        reasoner.close()
    rec = result.record
    assert rec.fallback and rec.outcome == "timeout"
    assert rec.backend == "local:stub"  # the part that timed out, not "local+rules(...)"
