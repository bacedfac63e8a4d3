"""Text at the boundaries: what people type going in, what hrtml prints going out.

Going in (`clean_message`): a chat message from any front end (the CLI's
argv, a browser, a simulated human) can hold unpaired surrogates (JSON's
"\\ud800", or invalid UTF-8 that Python decoded with surrogateescape), control
characters and terminal escape sequences. Any of those crashed the call
recorder (pydantic cannot write a lone surrogate as JSON) or reached the
model. They become U+FFFD or a space, and the text is NFC-normalised.

Going out (`printable`): layout names, model replies and anything else a file
or a model wrote is printed without its escape sequences and control
characters, so nothing it holds can move the cursor, retitle the window or
hide text in the user's terminal.
"""

from __future__ import annotations

import re
import unicodedata

_ESCAPES = re.compile(
    r"\x1b\][^\x07\x1b]*(?:\x07|\x1b\\)?"  # OSC ... BEL or ST (window titles, hyperlinks)
    r"|\x1b[P^_X][^\x1b]*(?:\x1b\\)?"  # DCS, PM, APC, SOS strings
    r"|\x1b\[[0-?]*[ -/]*[@-~]"  # CSI (colours, cursor moves, erase)
    r"|\x9b[0-?]*[ -/]*[@-~]"  # 8-bit CSI
    r"|\x1b[ -/]*[0-~]?"  # any other escape
)
_SURROGATES = re.compile("[\ud800-\udfff]")


def _controls(text: str, keep: str) -> str:
    return "".join(ch if ch in keep or unicodedata.category(ch) not in ("Cc", "Cf")
                   or ch in "\u200d" else " " for ch in text)


def clean_message(text: object) -> str:
    """A chat message fit to read, store and send: valid Unicode, one line, trimmed.

    Unpaired surrogates become U+FFFD, escape sequences are removed, other control
    and format characters become spaces, whitespace runs become one space.
    """
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    text = _SURROGATES.sub("\ufffd", str(text))
    text = unicodedata.normalize("NFC", _ESCAPES.sub("", text))
    return " ".join(_controls(text, "").split())


def printable(text: object) -> str:
    """Text safe to print to a terminal: no escape sequences, no control characters
    but newlines and tabs, no unpaired surrogates (which cannot be encoded)."""
    text = _SURROGATES.sub("\ufffd", str(text))
    return _controls(_ESCAPES.sub("", text), "\n\t")
