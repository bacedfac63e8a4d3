"""The litellm backend over real HTTP, against a local OpenAI-compatible stub server.

Nothing of litellm is mocked: every request goes through litellm and the
OpenAI client to a `ThreadingHTTPServer` on 127.0.0.1 that the test starts
(tests/openai_stub_server.py) and stops. No request leaves the machine.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time
from dataclasses import replace

import pytest
from helpers import built_in_pm
from helpers import start_situation as situation
from hrtml_plugins.llm_backends import litellm_backend
from hrtml_plugins.llm_backends.litellm_backend import (
    BackendNotReady,
    LitellmBackend,
    strict_schema,
)
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.errors import HrtmlError
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import (
    RESPONSE_MODELS,
    AssignmentAnswer,
    Classification,
    Context,
    RequestKind,
)

sys.path.insert(0, os.path.dirname(__file__))  # the stub server module sits beside this file
from openai_stub_server import Reply, StubServer

needs_litellm = pytest.mark.skipif(importlib.util.find_spec("litellm") is None,
                                   reason="litellm not installed (pip install 'hrtml[openai]')")

ASSIGN = json.dumps({"robot_subtask": 0, "human_subtask": 2, "instruction": "Get an onion."})


@pytest.fixture(autouse=True)
def clean_env(monkeypatch):
    """No real keys or base URLs from the developer's shell leak into a test."""
    for name in ("OPENAI_API_KEY", "ANTHROPIC_API_KEY", "HRTML_LLM_BASE_URL",
                 "HRTML_LLM_API_KEY", "OPENAI_BASE_URL", "OPENAI_API_BASE"):
        monkeypatch.delenv(name, raising=False)


@pytest.fixture
def server():
    with StubServer() as stub:
        yield stub


def render(kind: RequestKind, context: Context) -> list[dict[str, str]]:
    return [{"role": "system", "content": f"You plan for the robot. Answer {kind.value} in JSON."},
            {"role": "user", "content": context.model_dump_json(exclude={"kitchen": {"picture"}})}]


def reasoner(backend, **kw) -> Reasoner:
    return Reasoner(backend, fallback=RulesBackend(), render=render, **kw)


def stub_backend(server: StubServer, **kw) -> LitellmBackend:
    kw.setdefault("timeout", 10.0)
    return LitellmBackend("openai/stub", base_url=server.url, **kw)


# ------------------------------------------------------------------ calls --

@needs_litellm
def test_structured_answer_is_validated_and_used(server, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-real-secret")  # must not go to a base-URL server
    server.add(Reply.chat(ASSIGN, prompt_tokens=120, completion_tokens=30))
    backend = stub_backend(server)
    backend.check_ready()
    assert server.requests == []  # the check and the warm-up send nothing
    r = reasoner(backend)
    result = r.call(RequestKind.ASSIGN, situation())
    r.close()
    assert result.answer == AssignmentAnswer(robot_subtask=0, human_subtask=2,
                                             instruction="Get an onion.")
    rec = result.record
    assert (rec.outcome, rec.fallback, rec.attempts) == ("ok", False, 1)
    assert (rec.tokens_in, rec.tokens_out) == (120, 30)
    assert rec.backend == backend.name == "litellm:openai/stub"
    [sent] = server.requests
    assert sent.body["model"] == "stub"
    fmt = sent.body["response_format"]
    assert fmt["type"] == "json_schema"
    assert fmt["json_schema"]["schema"] == AssignmentAnswer.model_json_schema()
    assert [m["role"] for m in sent.messages] == ["system", "user"]  # as rendered
    assert sent.messages[0]["content"].endswith("Answer assign in JSON.")
    assert json.loads(sent.messages[1]["content"])["kitchen"]["layout"] == "easy"
    auth = {k.lower(): v for k, v in sent.headers.items()}["authorization"]
    assert "sk-real-secret" not in auth and auth == "Bearer sk-no-key-needed"
    assert backend.mode == "schema"


@needs_litellm
def test_malformed_answers_are_retried_with_the_error_shown_then_fall_back(server):
    server.add(Reply.chat("Sure! The robot should get an onion."),
               Reply.chat("{not json"),
               Reply.chat('{"robot_subtask": 99, "human_subtask": null}'))
    r = reasoner(stub_backend(server))
    result = r.call(RequestKind.ASSIGN, situation())
    r.close()
    rec = result.record
    assert rec.fallback and rec.outcome == "invalid" and rec.attempts == 3
    assert len(server.requests) == 3
    retry = server.requests[1].messages
    assert retry[-2] == {"role": "assistant", "content": "Sure! The robot should get an onion."}
    assert retry[-1]["role"] == "user"
    assert "That answer was refused" in retry[-1]["content"]
    assert "Invalid JSON" in retry[-1]["content"]
    assert server.requests[2].messages[-2]["content"] == "{not json"
    assert "refused" in server.requests[2].messages[-1]["content"]
    assert "subtask 99 does not exist" in rec.error  # the third answer, refused by the game
    assert result.answer.robot_subtask in (0, 2, 4)  # the rules backend's valid answer


@needs_litellm
def test_rate_limit_is_retried_after_the_servers_retry_after(server):
    server.add(Reply.error(429, "Rate limit reached", headers={"Retry-After": "0.3"}),
               Reply.chat(ASSIGN))
    backend = stub_backend(server)
    r = reasoner(backend)
    result = r.call(RequestKind.ASSIGN, situation())
    r.close()
    assert result.record.outcome == "ok" and not result.record.fallback
    assert result.record.attempts == 1  # one Reasoner attempt: the backend retried inside
    assert len(server.requests) == 2 and backend.rate_limited == 1
    assert server.requests[1].at - server.requests[0].at >= 0.25  # waited as asked


@needs_litellm
def test_rate_limits_back_off_exponentially_and_give_up_after_max_retries(server):
    import litellm

    for _ in range(3):
        server.add(Reply.error(429, "Rate limit reached"))
    backend = stub_backend(server, max_retries=2, backoff=0.1)
    start = time.perf_counter()
    with pytest.raises(litellm.RateLimitError):
        backend.complete(r_request(RequestKind.ASSIGN))
    assert len(server.requests) == 3  # 1 + max_retries: litellm itself retried nothing
    gaps = [b.at - a.at for a, b in zip(server.requests, server.requests[1:], strict=False)]
    assert gaps[0] >= 0.05 and gaps[1] >= 0.1  # 0.1 then 0.2 s, each jittered by 0.5-1.0
    assert time.perf_counter() - start < 5


def r_request(kind: RequestKind):
    from hrtml_core.reasoning.context import build_context
    from hrtml_core.reasoning.requests import Request

    s = situation()
    context = build_context(kind, s)
    return Request(kind=kind, context=context, situation=s, messages=render(kind, context))


@needs_litellm
def test_a_slow_server_times_out_and_the_rules_answer_within_the_deadline(server):
    server.add(Reply.chat(ASSIGN, delay=10))
    r = reasoner(stub_backend(server, timeout=0.5))
    start = time.perf_counter()
    result = r.call(RequestKind.ASSIGN, situation())
    took = time.perf_counter() - start
    r.close()
    assert took < 3  # the per-call timeout, not the server's 10 s
    assert result.record.fallback and result.record.outcome == "timeout"
    assert len(server.requests) == 1  # a timeout is not retried: the rules answer at once
    assert result.answer.robot_subtask in (0, 2, 4)


@needs_litellm
def test_the_reasoner_deadline_cuts_a_call_shorter_than_the_backend_timeout(server):
    server.add(Reply.chat('{"query_type": 2}', delay=10))
    r = reasoner(stub_backend(server, timeout=30), deadlines={RequestKind.CLASSIFY: 0.5})
    s = situation()
    s = replace(s, message="I will get the onions")
    start = time.perf_counter()
    result = r.call(RequestKind.CLASSIFY, s)
    assert time.perf_counter() - start < 2
    r.close()
    assert result.record.fallback and result.record.outcome == "timeout"


@needs_litellm
def test_a_server_without_json_schema_gets_json_mode_and_it_is_remembered(server):
    def no_schema(body):
        if body.get("response_format", {}).get("type") == "json_schema":
            return Reply.error(400, "response_format of type json_schema is not supported")
        return Reply.chat('{"query_type": 2}')

    server.add(no_schema, no_schema, no_schema)
    backend = stub_backend(server)
    s = situation()
    s = replace(s, message="I prefer to get the onions")
    r = reasoner(backend)
    first = r.call(RequestKind.CLASSIFY, s)
    second = r.call(RequestKind.CLASSIFY, s)
    r.close()
    assert first.answer == second.answer == Classification(query_type=2)
    assert not first.record.fallback and first.record.outcome == "ok"
    kinds = [req.body.get("response_format", {}).get("type") for req in server.requests]
    assert kinds == ["json_schema", "json_object", "json_object"]
    assert backend.mode == "json"
    assert "json" in server.requests[1].text.lower()  # JSON mode needs the word in the prompt


@needs_litellm
def test_a_format_the_server_rejects_entirely_is_sent_without_response_format(server):
    def plain_only(body):
        if "response_format" in body:
            return Reply.error(400, "unknown field response_format")
        return Reply.chat('{"query_type": 1}')

    server.add(plain_only, plain_only, plain_only)
    backend = stub_backend(server)
    s = situation()
    s = replace(s, message="add a step")
    result = reasoner(backend).call(RequestKind.CLASSIFY, s)
    assert result.answer == Classification(query_type=1)
    assert len(server.requests) == 3 and "response_format" not in server.requests[2].body
    assert backend.mode == "off"
    schema_note = server.requests[2].messages[0]["content"]
    assert "query_type" in schema_note or "json" in schema_note.lower()


@needs_litellm
def test_no_rendered_messages_sends_the_context_and_the_schema(server):
    server.add(Reply.chat(ASSIGN))
    result = Reasoner(stub_backend(server), fallback=RulesBackend()).call(RequestKind.ASSIGN,
                                                                           situation())
    assert result.record.outcome == "ok"
    [sent] = server.requests
    assert "robot_subtask" in sent.messages[0]["content"]  # the schema
    assert json.loads(sent.messages[1]["content"])["kitchen"]["layout"]


@needs_litellm
def test_a_bare_model_name_with_a_base_url_is_an_openai_compatible_model(server):
    server.add(Reply.chat(ASSIGN))
    backend = LitellmBackend("my-local-model", base_url=server.url, timeout=10)
    backend.check_ready()
    backend.complete(r_request(RequestKind.ASSIGN))
    assert server.requests[0].body["model"] == "my-local-model"
    assert backend.name == "litellm:my-local-model" and backend.inline is False


@needs_litellm
def test_the_base_url_comes_from_the_environment(server, monkeypatch):
    monkeypatch.setenv("HRTML_LLM_BASE_URL", server.url)
    monkeypatch.setenv("HRTML_LLM_API_KEY", "sk-local")
    server.add(Reply.chat(ASSIGN))
    backend = LitellmBackend("openai/stub")
    assert backend.base_url == server.url
    backend.check_ready()  # no OPENAI_API_KEY needed for a base-URL server
    backend.complete(r_request(RequestKind.ASSIGN))
    auth = {k.lower(): v for k, v in server.requests[0].headers.items()}["authorization"]
    assert auth == "Bearer sk-local"


@needs_litellm
def test_a_session_with_a_failing_server_falls_back_and_logs_every_call(server, tmp_path, pm):
    from hrtml_core.framework.humans import ScriptedHuman
    from hrtml_core.framework.session import Session, SessionConfig
    from hrtml_core.store import Store

    server.default = Reply.error(500, "model crashed")
    store = Store(tmp_path / "s.db")
    backend = stub_backend(server, timeout=5)
    session = Session(SessionConfig(layout="easy", mode="passive", seconds=5), ScriptedHuman(),
                      pm=built_in_pm(), sink=store, backend=backend)
    summary = session.run()
    assert summary.status == "finished" and summary.calls and summary.fallbacks == summary.calls
    calls = store.backend_calls(summary.trial_id)
    assert calls and all(c.backend == "litellm:openai/stub" and c.fallback for c in calls)
    assert all("model crashed" in (c.error or "") for c in calls)
    assert len(server.requests) == 3 * len(calls)  # three attempts each, no hidden retries
    store.close()


# -------------------------------------------------------------- set-up ----

@needs_litellm
def test_a_missing_api_key_is_a_clear_error_before_the_game_starts(monkeypatch):
    backend = LitellmBackend("openai/gpt-4o")  # building it needs nothing yet
    with pytest.raises(BackendNotReady, match="OPENAI_API_KEY") as caught:
        backend.check_ready()
    assert isinstance(caught.value, HrtmlError)
    assert "export OPENAI_API_KEY" in str(caught.value)
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")
    backend.check_ready()


@needs_litellm
def test_an_api_key_variable_of_ones_own_is_checked(monkeypatch):
    monkeypatch.delenv("MY_LLM_KEY", raising=False)
    backend = LitellmBackend("openai/gpt-4o", api_key_env="MY_LLM_KEY")
    with pytest.raises(BackendNotReady, match=r"\$MY_LLM_KEY"):
        backend.check_ready()
    monkeypatch.setenv("MY_LLM_KEY", "sk-x")
    backend.check_ready()


@needs_litellm
def test_local_providers_need_no_key_and_unknown_providers_are_named(monkeypatch):
    monkeypatch.delenv("OLLAMA_API_BASE", raising=False)
    LitellmBackend("ollama/llama3.1").check_ready()  # litellm defaults to localhost:11434
    with pytest.raises(BackendNotReady, match="provider/model"):
        LitellmBackend("no-such-model-anywhere").check_ready()


def test_missing_litellm_names_the_extra(monkeypatch):
    monkeypatch.setattr(litellm_backend, "_litellm", None)
    monkeypatch.setitem(sys.modules, "litellm", None)  # import litellm -> ImportError
    with pytest.raises(BackendNotReady, match=r"pip install 'hrtml\[openai\]'"):
        LitellmBackend("openai/gpt-4o").check_ready()


def test_importing_the_plugin_does_not_import_litellm():
    import subprocess

    code = ("import sys, hrtml_plugins.llm_backends.litellm_backend as m; "
            "m.LitellmBackend('openai/gpt-4o'); print('litellm' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


@needs_litellm
def test_litellm_is_set_up_offline_and_quiet():
    litellm = litellm_backend.import_litellm()
    for name in litellm_backend.OFFLINE_ENV:
        assert name in os.environ, name
    assert litellm.telemetry is False and litellm.suppress_debug_info is True


@pytest.mark.slow
@needs_litellm
def test_litellm_is_imported_offline_in_a_fresh_process():
    """The import uses litellm's bundled model data: no download is tried (nor warned about)."""
    import subprocess

    code = ("import hrtml_plugins.llm_backends.litellm_backend as m, os, time; t = time.time(); "
            "m.import_litellm(); print(os.environ['LITELLM_LOCAL_MODEL_COST_MAP'], "
            "round(time.time() - t, 1))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=120)
    assert out.returncode == 0 and out.stdout.split()[0] == "True", out.stderr
    assert "Failed to fetch" not in out.stderr and "cost map" not in out.stderr


def test_structured_output_schemas_are_strict_for_openai():
    for model in RESPONSE_MODELS.values():
        schema = strict_schema(model.model_json_schema())
        text = json.dumps(schema)
        assert '"oneOf"' not in text and '"default"' not in text
        assert '"discriminator"' not in text and '"prefixItems"' not in text

        def check(node):
            if isinstance(node, dict):
                if "$ref" in node:
                    assert list(node) == ["$ref"]
                if "properties" in node:
                    assert node["additionalProperties"] is False
                    assert sorted(node["required"]) == sorted(node["properties"])
                for value in node.values():
                    check(value)
            elif isinstance(node, list):
                for value in node:
                    check(value)

        check(schema)


def test_bad_options_are_refused_at_once():
    with pytest.raises(BackendNotReady, match="structured"):
        LitellmBackend("openai/gpt-4o", structured="xml")
    with pytest.raises(BackendNotReady, match="needs a model"):
        LitellmBackend(" ")
