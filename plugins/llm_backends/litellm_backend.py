"""The `litellm` backend: hosted models (OpenAI, Anthropic, Gemini, ...) and OpenAI-compatible
servers.

Any litellm model string works (`openai/gpt-4o`, `anthropic/claude-3-5-sonnet-latest`,
`ollama/llama3.1`, ...). A *base URL* (`base_url=`, or the environment variable
`HRTML_LLM_BASE_URL`) points it at an OpenAI-compatible server instead (vLLM,
llama.cpp's server, LM Studio, a proxy); a model name without a provider is
then sent as an OpenAI-compatible one (`openai/<name>`).

What the backend adds on top of `litellm.completion` (see docs/backends-hosted.md):

- **Keys from the environment, checked before the game starts.** `check_ready()`
  raises `BackendNotReady` naming the variable to set (litellm's
  `validate_environment`). A base-URL server needs no key: a dummy is sent, never
  the provider's real key (set `HRTML_LLM_API_KEY` or `api_key_env=` if the server
  wants one).
- **Structured outputs where the provider has them.** `response_format` carries the
  JSON schema of the request's response model (strict structured outputs for
  OpenAI and Azure); an OpenAI-compatible server is tried with the schema first.
  A server that rejects a format is asked again with the next weaker one
  (schema -> JSON mode -> plain), and the backend remembers what worked. The
  Reasoner validates every answer whatever the format.
- **Honest timeouts and retries.** Each HTTP call has `timeout` seconds (past it the
  backend raises `BackendTimeout`, a `TimeoutError`, which the Reasoner logs as a
  timeout and falls back). litellm's and the OpenAI client's own retries are off;
  rate limits (429) and "service unavailable" (503) are retried here, up to
  `max_retries` times, with exponential backoff and jitter, honouring `Retry-After`.
- **Offline import.** litellm is imported on first use, with its model-cost-map
  fetch and other start-up downloads switched off, so nothing phones home.
"""

from __future__ import annotations

import os
import random
import threading
import time
import warnings
from typing import Any

from hrtml_plugins.llm_backends.litellm_format import (
    completion,
    format_rejected,
    messages,
    response_format,
    retry_after,
    strict_schema,
    supports_schema,
)

from hrtml_core.errors import HrtmlError
from hrtml_core.reasoning.backend import Backend
from hrtml_core.reasoning.requests import Completion, Request

ENV_BASE_URL = "HRTML_LLM_BASE_URL"
"""Base URL of an OpenAI-compatible server, when `base_url=` is not given."""
ENV_API_KEY = "HRTML_LLM_API_KEY"
"""Optional key for a base-URL server (otherwise a dummy key is sent)."""
NO_KEY = "sk-no-key-needed"

OFFLINE_ENV = {
    "LITELLM_LOCAL_MODEL_COST_MAP": "True",
    "LITELLM_OFFLINE_MODE": "true",
    "LITELLM_LOCAL_ANTHROPIC_BETA_HEADERS": "True",
    "LITELLM_LOCAL_BLOG_POSTS": "True",
}
"""Set (unless already set) before litellm is imported: use its bundled data, fetch nothing."""

LOCAL_PROVIDERS = frozenset({"ollama", "ollama_chat", "lm_studio", "llamafile", "hosted_vllm",
                             "vllm"})
"""Providers served on this machine by default: their `*_API_BASE` variable is optional."""

STRICT_PROVIDERS = frozenset({"openai", "azure"})
"""Providers whose structured outputs take `strict: true` (with the schema made strict)."""

MODES = ("strict", "schema", "json", "off")
"""Response formats, strongest first: strict JSON schema, JSON schema, JSON mode, none."""

INSTALL_HINT = "pip install 'hrtml[openai]'"


class BackendNotReady(HrtmlError):
    """The backend cannot run: a missing extra, an unknown model string or a missing key."""


class BackendTimeout(TimeoutError):
    """The model did not answer within the backend's per-call timeout.

    A `TimeoutError`, so the Reasoner records the call as a timeout and falls
    back at once instead of retrying.
    """


_litellm: Any = None
_import_lock = threading.Lock()


def import_litellm() -> Any:
    """litellm, imported once, offline and quiet; a clear error if the extra is missing."""
    global _litellm
    if _litellm is not None:
        return _litellm
    with _import_lock:
        if _litellm is None:
            for name, value in OFFLINE_ENV.items():
                os.environ.setdefault(name, value)
            try:
                import litellm
            except ImportError as exc:
                raise BackendNotReady(
                    f"the litellm backend needs the litellm package ({exc}); install the "
                    f"extra: {INSTALL_HINT}") from None
            litellm.telemetry = False
            litellm.suppress_debug_info = True
            litellm.num_retries = 0
            _litellm = litellm
    return _litellm


class LitellmBackend(Backend):
    """A reasoning backend over `litellm.completion`; runs beside the game loop (not inline).

    `options` go to `litellm.completion` (temperature, max_tokens, seed, ...),
    except these, which tune the backend itself:

    - `structured`: "auto" (default), "strict", "schema", "json" or "off": the
      strongest response format to try (auto: strict for OpenAI/Azure models that
      have structured outputs, schema for those that have them elsewhere and for
      base-URL servers, JSON mode otherwise).
    - `backoff`: the first wait after a rate limit, in seconds (1.0; doubled each time).
    - `max_backoff`: the longest single wait, `Retry-After` included (10.0).
    """

    inline = False

    def __init__(self, model: str, base_url: str | None = None, api_key_env: str | None = None,
                 timeout: float = 30.0, max_retries: int = 3, **options: Any) -> None:
        if not model or not model.strip():
            raise BackendNotReady("the litellm backend needs a model, e.g. openai/gpt-4o")
        self.model = model.strip()
        self.base_url = (base_url or os.environ.get(ENV_BASE_URL) or "").strip() or None
        self.api_key_env = api_key_env or None
        self.timeout = float(timeout)
        self.max_retries = max(0, int(max_retries))
        structured = str(options.pop("structured", "auto"))
        if structured != "auto" and structured not in MODES:
            raise BackendNotReady(f"structured={structured!r}: expected auto or one of "
                                  + ", ".join(MODES))
        self.structured = structured
        self.backoff = float(options.pop("backoff", 1.0))
        self.max_backoff = float(options.pop("max_backoff", 10.0))
        self.options = options
        self.name = f"litellm:{self.model}"
        self.mode: str | None = None
        """The response format that last worked (None before the first answer)."""
        self.rate_limited = 0
        """How many rate-limit waits this backend has made (for reports)."""
        self._resolved: tuple[str, str] | None = None
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        where = f", base_url={self.base_url!r}" if self.base_url else ""
        return f"LitellmBackend({self.model!r}{where})"

    # ------------------------------------------------------------ set-up --
    def _resolve(self) -> tuple[str, str]:
        """(the model string sent to litellm, its provider)."""
        if self._resolved is None:
            litellm = import_litellm()
            model = self.model
            try:
                provider = litellm.get_llm_provider(model)[1]
            except Exception:  # noqa: BLE001 - litellm raises its own kinds for unknown models
                if not self.base_url:
                    raise BackendNotReady(
                        f"litellm does not know which provider serves {model!r}: write it as "
                        "provider/model (openai/gpt-4o, anthropic/claude-3-5-sonnet-latest, "
                        f"ollama/llama3.1), or give a base URL ({ENV_BASE_URL}) for an "
                        "OpenAI-compatible server") from None
                model, provider = f"openai/{model}", "openai"
            self._resolved = (model, provider)
        return self._resolved

    def check_ready(self) -> None:
        """Raise `BackendNotReady` (naming what to install or set) unless calls can be made.

        Call it before the game starts: it imports litellm, resolves the
        model's provider, checks that the key it needs is in the environment and
        warms litellm up (`warm_up`). It sends no request anywhere.
        """
        litellm = import_litellm()
        model, provider = self._resolve()
        self._check_key(litellm, model, provider)
        self.warm_up()

    def warm_up(self) -> None:
        """Run litellm's call path once on a canned answer (no request is sent).

        litellm loads much of itself lazily on the first call (seconds on a
        slow machine); paying that before the game keeps it out of the first
        decision's latency. Best effort: a failure here is left to the first call.
        """
        litellm = import_litellm()
        model, _ = self._resolve()
        try:
            with warnings.catch_warnings():  # litellm's own pydantic noise, not the user's
                warnings.simplefilter("ignore")
                litellm.completion(model=model, messages=[{"role": "user", "content": "{}"}],
                                   mock_response="{}", api_key=self._api_key() or NO_KEY,
                                   num_retries=0)
        except Exception:  # noqa: BLE001, S110 - only a warm-up
            pass

    def _check_key(self, litellm: Any, model: str, provider: str) -> None:
        if self.api_key_env:
            if not os.environ.get(self.api_key_env):
                raise BackendNotReady(
                    f"the {self.name} backend reads its API key from ${self.api_key_env}, "
                    f"which is not set: export {self.api_key_env}=...")
            return
        if self.base_url:
            return  # an OpenAI-compatible server: a dummy key will do
        try:
            env = litellm.validate_environment(model)
        except Exception as exc:  # noqa: BLE001 - litellm could not tell: the first call will
            env = {"missing_keys": [], "error": str(exc)}
        missing = [k for k in env.get("missing_keys") or []
                   if not (provider in LOCAL_PROVIDERS and k.endswith("_API_BASE"))]
        if missing:
            names = ", ".join(missing)
            raise BackendNotReady(
                f"the {self.name} backend needs {names} in the environment (not set): "
                f"export {missing[0]}=... before starting, or point --llm at an "
                f"OpenAI-compatible server with {ENV_BASE_URL}")

    def _api_key(self) -> str | None:
        if self.api_key_env:
            return os.environ.get(self.api_key_env) or None
        if self.base_url:
            return os.environ.get(ENV_API_KEY) or NO_KEY
        return None  # litellm reads the provider's own variable

    def _modes(self, provider: str, model: str) -> list[str]:
        if self.mode is not None:
            start = self.mode
        elif self.structured != "auto":
            start = self.structured
        elif self.base_url:
            start = "schema"
        elif supports_schema(import_litellm(), model):
            start = "strict" if provider in STRICT_PROVIDERS else "schema"
        else:
            start = "json"
        return list(MODES[MODES.index(start):])

    # -------------------------------------------------------------- calls --
    def complete(self, request: Request) -> Completion:
        litellm = import_litellm()
        model, provider = self._resolve()
        base: dict[str, Any] = {"model": model, "timeout": self.timeout, "num_retries": 0,
                                "max_retries": 0, **self.options}
        if self.base_url:
            base["api_base"] = self.base_url
        key = self._api_key()
        if key:
            base["api_key"] = key
        modes = self._modes(provider, model)
        for i, mode in enumerate(modes):
            kwargs = dict(base, messages=messages(request, mode))
            fmt = response_format(request, mode)
            if fmt is not None:
                kwargs["response_format"] = fmt
            try:
                response = self._with_backoff(litellm, kwargs)
            except Exception as exc:
                if i + 1 < len(modes) and format_rejected(litellm, exc):
                    continue  # the server refused this format: try the next weaker one
                raise
            with self._lock:
                self.mode = mode
            return completion(response)
        raise AssertionError("unreachable")  # the last mode either returns or raises

    def _with_backoff(self, litellm: Any, kwargs: dict[str, Any]) -> Any:
        waits = 0
        while True:
            try:
                return litellm.completion(**kwargs)
            except litellm.Timeout as exc:
                raise BackendTimeout(f"{self.name}: no answer within {self.timeout:g} s") \
                    from exc
            except (litellm.RateLimitError, litellm.ServiceUnavailableError) as exc:
                if waits >= self.max_retries:
                    raise
                delay = retry_after(exc)
                if delay is None:
                    delay = self.backoff * 2 ** waits * random.uniform(0.5, 1.0)
                delay = max(0.0, min(delay, self.max_backoff))
                waits += 1
                with self._lock:
                    self.rate_limited += 1
                time.sleep(delay)

__all__ = ["ENV_API_KEY", "ENV_BASE_URL", "BackendNotReady", "BackendTimeout", "LitellmBackend",
           "import_litellm", "strict_schema"]
