"""Choosing the reasoning backend from a ``--llm`` value.

Accepted forms (:data:`FORMS`):

- ``rules``: no model (the planners and graph algorithms answer);
- ``local`` / ``local:PATH``: llama.cpp with the bundled SmolLM2-135M, or any GGUF file;
- ``replay:DB``: answers replayed from the LLM calls stored in a trial database;
- ``PROVIDER/MODEL`` (anything with a ``/``: ``openai/gpt-4o``, ``ollama/llama3.1``): a
  hosted or served model through litellm;
- ``auto`` (the default): a hosted model when one is configured (the ``HRTML_LLM``
  environment variable, or ``llm = "..."`` in ``~/.config/hrtml/config.toml``), else the
  bundled local model when the ``local`` extra is installed, else ``rules``;
- any other registered backend name, optionally ``NAME:ARG``.

Backends are built through the ``llm_backend`` registry, so this module imports no
concrete backend. A factory may carry an ``available() -> bool`` attribute, which
``auto`` uses to see whether the local backend can run without importing it.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hrtml_core.errors import HrtmlError

if TYPE_CHECKING:
    from hrtml_core.plugins import HrtmlPluginManager
    from hrtml_core.reasoning.backend import ReasoningBackend
    from hrtml_core.reasoning.caller import Renderer

ENV_VAR = "HRTML_LLM"
CONFIG_ENV_VAR = "HRTML_CONFIG"
"""Path of the config file, overriding ``$XDG_CONFIG_HOME/hrtml/config.toml``."""

FORMS = ("auto", "rules", "local", "local:PATH.gguf", "replay:DB",
         "PROVIDER/MODEL (litellm, e.g. openai/gpt-4o, ollama/llama3.1)",
         "NAME[:ARG] (a registered backend)")


class BackendSpecError(HrtmlError):
    """A ``--llm`` value that names no backend."""


@dataclass(frozen=True)
class Choice:
    """What a ``--llm`` value resolved to: a registered backend, its argument, and why."""

    spec: str
    name: str
    arg: str | None = None
    reason: str = ""

    def describe(self) -> str:
        what = self.name if self.arg is None else f"{self.name} ({self.arg})"
        return f"{what}: {self.reason}" if self.reason else what


def config_path() -> Path:
    """Where the user's config file is looked for."""
    if os.environ.get(CONFIG_ENV_VAR):
        return Path(os.environ[CONFIG_ENV_VAR]).expanduser()
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "hrtml" / "config.toml"


def configured_llm() -> tuple[str, str] | None:
    """The configured model (``HRTML_LLM``, then the config file) and where it came from."""
    env = os.environ.get(ENV_VAR, "").strip()
    if env and env != "auto":
        return env, f"${ENV_VAR}"
    path = config_path()
    if path.is_file():
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise HrtmlError(f"{path}: cannot read the config file: {exc}") from exc
        value = data.get("llm")
        if value is not None and not isinstance(value, str):
            raise HrtmlError(f"{path}: llm must be a string like \"openai/gpt-4o\", "
                             f"got {value!r}")
        if value and value.strip() and value.strip() != "auto":
            return value.strip(), str(path)
    return None


def _registry(pm: HrtmlPluginManager | None) -> Any:
    from hrtml_core.plugins import require_manager

    return require_manager(pm, "choosing a --llm backend").registry("llm_backend")


def _local_available(pm: HrtmlPluginManager | None) -> bool:
    reg = _registry(pm)
    if "local" not in reg:
        return False
    probe = getattr(reg.get("local"), "available", None)
    try:
        return bool(probe()) if callable(probe) else False
    except Exception:  # noqa: BLE001 - a probe that fails means "not available"
        return False


def choose(spec: str | None = "auto", pm: HrtmlPluginManager | None = None) -> Choice:
    """Parse a ``--llm`` value into a :class:`Choice`, without building the backend."""
    raw = (spec or "auto").strip()
    if raw == "auto":
        configured = configured_llm()
        if configured is not None:
            value, origin = configured
            inner = choose(value, pm)
            return Choice(raw, inner.name, inner.arg, f"auto: configured in {origin}")
        if _local_available(pm):
            return Choice(raw, "local", None, "auto: no hosted model configured "
                          f"(${ENV_VAR} or {config_path()}); the local extra is installed "
                          "(bundled SmolLM2-135M-Instruct)")
        return Choice(raw, "rules", None, "auto: no hosted model configured "
                      f"(${ENV_VAR} or {config_path()}) and the local extra is not installed "
                      "(pip install 'hrtml[local]')")
    if not raw:
        raise BackendSpecError(_unknown(raw, pm))
    name, sep, arg = raw.partition(":")
    if name == "rules" and not sep:
        return Choice(raw, "rules", None, "no model")
    if name == "local":
        if sep and not arg:
            raise BackendSpecError("local: give a model file after the colon "
                                   "(local:/path/model.gguf), or plain 'local'")
        return Choice(raw, "local", arg or None,
                      "llama.cpp, " + ("GGUF file" if arg else "bundled SmolLM2-135M-Instruct"))
    if name == "replay":
        if not arg:
            raise BackendSpecError("replay needs the trial database: replay:PATH.db")
        return Choice(raw, "replay", arg, "answers replayed from a trial database")
    if name == "litellm" and arg:
        return Choice(raw, "litellm", arg, "litellm")
    if "/" in raw:
        return Choice(raw, "litellm", raw, "litellm")
    if name in _registry(pm):
        return Choice(raw, name, arg or None, "registered backend")
    raise BackendSpecError(_unknown(raw, pm))


def _unknown(raw: str, pm: HrtmlPluginManager | None) -> str:
    names = ", ".join(_registry(pm).names()) or "(none)"
    return (f"unknown --llm value {raw!r}; accepted forms: {'; '.join(FORMS)}. "
            f"Registered backends: {names}")


def resolve_backend(spec: str | None = "auto",
                    pm: HrtmlPluginManager | None = None) -> ReasoningBackend:
    """Build the backend a ``--llm`` value names (see :data:`FORMS`)."""
    choice = choose(spec, pm)
    factory = _registry(pm).get(choice.name)
    backend = factory(choice.arg) if choice.arg is not None else factory()
    try:
        backend.choice = choice  # so callers can say what was chosen, and why
    except AttributeError:
        pass
    return backend


def describe_choice(spec: str | None = "auto", pm: HrtmlPluginManager | None = None) -> str:
    """One line saying which backend a ``--llm`` value picks and why, e.g. for ``auto``."""
    return choose(spec, pm).describe()


def renderer_for(prompts: str | None, backend: Any,
                 pm: HrtmlPluginManager | None = None) -> Renderer | None:
    """The renderer a session gives its Reasoner: the named or folder set, else the default
    one for every backend that reads messages (none for the in-process rules backend)."""
    if prompts is None and getattr(backend, "inline", False):
        return None
    from hrtml_core.reasoning.prompts import resolve_prompt_set

    return resolve_prompt_set(prompts, pm).render  # type: ignore[arg-type]


__all__ = [
    "FORMS",
    "BackendSpecError",
    "Choice",
    "choose",
    "config_path",
    "configured_llm",
    "describe_choice",
    "renderer_for",
    "resolve_backend",
]
