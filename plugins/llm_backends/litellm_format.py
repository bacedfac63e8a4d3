"""What litellm is sent and how its replies are read: response formats, strict schemas,
the schema note for JSON mode, messages, Retry-After, and completions.

Kept apart from `litellm_backend` (readiness, keys, modes, backoff) so each reads alone;
nothing here imports litellm: the module object is passed in where it is needed.
"""

from __future__ import annotations

import copy
import email.utils
import json
import time
from typing import Any

from hrtml_core.reasoning.requests import Completion, Request


def supports_schema(litellm: Any, model: str) -> bool:
    try:
        return bool(litellm.supports_response_schema(model))
    except Exception:  # noqa: BLE001 - unknown to litellm: no schema support
        return False


def format_rejected(litellm: Any, exc: Exception) -> bool:
    """Whether a failed call looks like the server refusing the request's shape (HTTP 400/422)."""
    if isinstance(exc, litellm.ContextWindowExceededError | litellm.ContentPolicyViolationError):
        return False
    return isinstance(exc, litellm.BadRequestError | litellm.UnprocessableEntityError
                      | litellm.UnsupportedParamsError)


def retry_after(exc: Exception) -> float | None:
    """Seconds the server asked us to wait (`retry-after-ms` or `Retry-After`), if it did."""
    headers = getattr(exc, "litellm_response_headers", None)
    if headers is None:
        response = getattr(exc, "response", None)
        headers = getattr(response, "headers", None)
    if not headers:
        return None
    try:
        ms = headers.get("retry-after-ms")
        if ms is not None:
            return float(ms) / 1000
        value = headers.get("retry-after")
    except (AttributeError, TypeError, ValueError):
        return None
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        pass
    try:
        when = email.utils.parsedate_to_datetime(value)
    except (TypeError, ValueError):
        return None
    return max(0.0, when.timestamp() - time.time())


def strict_schema(schema: dict[str, Any]) -> dict[str, Any]:
    """The schema rewritten for OpenAI's strict structured outputs.

    Every object closes (`additionalProperties: false`) and requires all of its
    properties; keywords strict mode refuses go (defaults, string lengths,
    discriminators, siblings of a `$ref`); `oneOf` becomes `anyOf`, `const` a
    one-value `enum`, a tuple's `prefixItems` plain `items`. What is dropped is still enforced by
    the pydantic validation afterwards.
    """
    out = copy.deepcopy(schema)

    def walk(node: Any) -> None:
        if isinstance(node, list):
            for item in node:
                walk(item)
            return
        if not isinstance(node, dict):
            return
        for key in ("default", "discriminator", "maxLength", "minLength"):
            node.pop(key, None)
        if "$ref" in node:  # a reference may not have siblings
            for key in [k for k in node if k != "$ref"]:
                del node[key]
            return
        if "oneOf" in node:
            node["anyOf"] = node.pop("oneOf")
        if "const" in node:
            node["enum"] = [node.pop("const")]
        if "prefixItems" in node:
            parts = node.pop("prefixItems")
            node["items"] = parts[0] if all(p == parts[0] for p in parts) else {"anyOf": parts}
        if node.get("type") == "object" or "properties" in node:
            props = node.setdefault("properties", {})
            node["required"] = list(props)
            node["additionalProperties"] = False
        for key, value in node.items():
            if key in ("properties", "$defs", "definitions"):
                for sub in value.values():  # a mapping of names to schemas
                    walk(sub)
            elif isinstance(value, dict | list):
                walk(value)

    walk(out)
    return out


def response_format(request: Request, mode: str) -> dict[str, Any] | None:
    if mode == "off":
        return None
    if mode == "json":
        return {"type": "json_object"}
    model = request.response_model
    schema = model.model_json_schema()
    spec: dict[str, Any] = {"name": model.__name__, "schema": schema}
    if mode == "strict":
        spec = {"name": model.__name__, "schema": strict_schema(schema), "strict": True}
    return {"type": "json_schema", "json_schema": spec}


def schema_note(request: Request) -> str:
    schema = json.dumps(request.response_model.model_json_schema(), separators=(",", ":"))
    return ("Answer with one JSON object only, no prose and no code fences. It must match "
            f"this JSON schema:\n{schema}")


def messages(request: Request, mode: str) -> list[dict[str, str]]:
    """The request's messages; a JSON instruction is added where the format does not carry one.

    With no rendered messages (no prompt set) the context itself is sent.
    JSON mode needs the word JSON in the prompt (OpenAI refuses it otherwise),
    and a plain request needs the schema spelled out.
    """
    messages = [dict(m) for m in request.messages]
    if not messages:
        context = request.context.model_dump_json(exclude={"kitchen": {"picture"}})
        return [
            {"role": "system", "content": "You are the robot chef's planner in a cooperative "
             f"kitchen game. Task: {request.kind.value}. " + schema_note(request)},
            {"role": "user", "content": context},
        ]
    if mode in ("json", "off") and not any("json" in str(m.get("content", "")).lower()
                                           for m in messages):
        messages.insert(0, {"role": "system", "content": schema_note(request)})
    return messages


def completion(response: Any) -> Completion:
    message = response.choices[0].message
    text = getattr(message, "content", None)
    if not text:
        calls = getattr(message, "tool_calls", None) or []
        if calls:  # some providers answer structured output as a tool call
            text = calls[0].function.arguments
    usage = getattr(response, "usage", None)
    return Completion(text=text or "",
                      tokens_in=int(getattr(usage, "prompt_tokens", 0) or 0),
                      tokens_out=int(getattr(usage, "completion_tokens", 0) or 0))
