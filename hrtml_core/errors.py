"""User-facing errors: the CLI prints them as one readable line and exits with status 2."""

from __future__ import annotations


class HrtmlError(Exception):
    """Base of every error that is the user's to fix (bad input, unknown name, missing extra)."""


class LayoutError(HrtmlError):
    """A layout file that cannot be used: names the file, the line and what was expected."""

    def __init__(self, source: str, message: str, line: int | None = None,
                 expected: str | None = None) -> None:
        self.source = source
        self.line = line
        self.problem = message
        self.expected = expected
        where = f"{source}:{line}" if line is not None else source
        text = f"{where}: {message}"
        if expected:
            text += f" (expected {expected})"
        super().__init__(text)
