"""What a browser tab may send, as pydantic models, and the guards in front of them.

Every incoming WebSocket message is checked for size, rate and schema before
anything acts on it: a bad one gets an `error` message back and is dropped; a
tab that keeps flooding is closed. Nothing here imports the web framework.
"""

from __future__ import annotations

import time
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

MAX_MESSAGE_BYTES = 4096
"""Largest message acted on; a bigger one is answered with an error and dropped."""
MAX_FRAME_BYTES = 2 * 1024 * 1024
"""Largest WebSocket frame the server reads at all (bigger ones close the socket, 1009)."""
RATE_PER_SECOND = 30.0
"""Sustained messages per second a tab may send (keys auto-repeat at about 30 a second)."""
RATE_BURST = 60.0
FLOOD_DROPS = 200
"""Messages dropped for rate within `FLOOD_WINDOW` seconds before the socket is closed."""
FLOOD_WINDOW = 10.0


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Key(_Message):
    """A key press: one chef action on the next tick."""

    type: Literal["key"]
    action: Literal["up", "down", "left", "right", "stay", "interact"]


class Chat(_Message):
    """A line typed in the chat box (sending it resumes the game)."""

    type: Literal["chat"]
    text: str = Field(min_length=1, max_length=500)


class Answer(_Message):
    """A yes/no button under a robot's suggestion or question."""

    type: Literal["answer"]
    value: Literal["yes", "no"]


class OpenChat(_Message):
    """The chat box was opened: the game pauses."""

    type: Literal["open_chat"]


class Resume(_Message):
    """Resume (Escape or the resume button): closes the conversation."""

    type: Literal["resume"]


class SurveyValue(_Message):
    """One questionnaire answer, stored the moment it is given."""

    type: Literal["survey"]
    question: str = Field(min_length=1, max_length=80, pattern=r"^[A-Za-z0-9_:.\-]+$")
    value: int | float | str | None = Field(union_mode="left_to_right")


class Next(_Message):
    """The participant asks for the next step (the server checks the page is complete)."""

    type: Literal["next"]


ClientMessage = Annotated[Key | Chat | Answer | OpenChat | Resume | SurveyValue | Next,
                          Field(discriminator="type")]
PLAY_KINDS = frozenset({"key", "chat", "answer", "open_chat", "resume"})
STUDY_KINDS = PLAY_KINDS | {"survey", "next"}

_ADAPTER: TypeAdapter[Any] = TypeAdapter(ClientMessage)


class BadMessage(ValueError):
    """A message that is dropped, with the reason sent back to the tab."""


def parse(raw: str | bytes, allowed: frozenset[str] = PLAY_KINDS) -> Any:
    """A validated message, or BadMessage saying in one line what is wrong with it."""
    size = len(raw.encode() if isinstance(raw, str) else raw)
    if size > MAX_MESSAGE_BYTES:
        raise BadMessage(f"message too large ({size} bytes; the limit is "
                         f"{MAX_MESSAGE_BYTES})")
    try:
        message = _ADAPTER.validate_json(raw)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first.get("loc", ())) or "message"
        if first.get("type") == "json_invalid":
            raise BadMessage("malformed JSON") from None
        if first.get("type") == "union_tag_invalid":
            raise BadMessage(f"unknown message type; known: {', '.join(sorted(allowed))}") \
                from None
        raise BadMessage(f"invalid message: {where}: {first.get('msg')}") from None
    if message.type not in allowed:
        raise BadMessage(f"message type {message.type!r} is not accepted here; known: "
                         f"{', '.join(sorted(allowed))}")
    return message


class RateLimit:
    """A token bucket per tab, plus the flood rule: too many drops and the tab is closed."""

    def __init__(self, rate: float = RATE_PER_SECOND, burst: float = RATE_BURST,
                 clock: Any = time.monotonic) -> None:
        self.rate = rate
        self.burst = burst
        self.clock = clock
        self.tokens = burst
        self.last = clock()
        self.drops: list[float] = []
        self.last_warning = -1e9

    def allow(self) -> bool:
        now = self.clock()
        self.tokens = min(self.burst, self.tokens + (now - self.last) * self.rate)
        self.last = now
        if self.tokens >= 1:
            self.tokens -= 1
            return True
        self.drops = [t for t in self.drops if now - t < FLOOD_WINDOW] + [now]
        return False

    @property
    def flooding(self) -> bool:
        return len(self.drops) >= FLOOD_DROPS

    def should_warn(self) -> bool:
        """Say "slow down" at most once a second, not once per dropped message."""
        now = self.clock()
        if now - self.last_warning >= 1.0:
            self.last_warning = now
            return True
        return False


def error(text: str) -> dict[str, Any]:
    return {"type": "error", "text": text}
