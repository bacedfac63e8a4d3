"""The browser interface: `hrtml play`, `hrtml study` and `hrtml replay` (the `web` extra).

Web imports the framework and the store, never the reverse; fastapi and
uvicorn are imported inside `server` only, after `require_web()`.
"""

from __future__ import annotations

from hrtml_core.errors import HrtmlError


class WebError(HrtmlError):
    """The web interface cannot start (a missing extra, a bad protocol file...)."""


def require_web() -> None:
    """One clear line naming the extra when fastapi or uvicorn is missing."""
    import importlib.util

    missing = [m for m in ("fastapi", "uvicorn") if importlib.util.find_spec(m) is None]
    if missing:
        raise WebError(f"the browser interface needs {', '.join(missing)}: "
                       "pip install 'hrtml[web]'")
