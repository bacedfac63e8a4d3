"""Loading a layout: a built-in one by name, or a file by path in either format.

The front door to the layout readers: `layout_toml` reads hrtml's TOML,
`layout_overcooked` reads Overcooked-AI's `.layout` dict literals, and both
end in `layout_checks` (see docs/layout-format.md).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from hrtml_core.errors import LayoutError
from hrtml_core.kitchen.layout import Layout
from hrtml_core.kitchen.layout_overcooked import parse_overcooked
from hrtml_core.kitchen.layout_toml import parse_native

_BUILTIN_PACKAGE = "hrtml_core.layouts"


def builtin_layout_names() -> list[str]:
    """Names of the layouts that ship with hrtml."""
    folder = resources.files(_BUILTIN_PACKAGE)
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


MAX_FILE_BYTES = 1_000_000
"""Largest layout file read (the largest grid accepted is far smaller)."""


def parse_layout(text: str, source: str, name: str | None = None, *,
                 allow_unsolvable: bool = False) -> Layout:
    """Parse layout text, choosing the format from the source's suffix."""
    if source.endswith(".layout"):
        return parse_overcooked(text, source, name, allow_unsolvable=allow_unsolvable)
    return parse_native(text, source, name, allow_unsolvable=allow_unsolvable)


def load_layout(name_or_path: str | Path, *, allow_unsolvable: bool = False) -> Layout:
    """A built-in layout by name, or a `.toml` / `.layout` file by path.

    A kitchen whose orders the chefs cannot make is refused unless
    `allow_unsolvable` (or the TOML file's `allow_unsolvable = true`).
    """
    text_name = str(name_or_path)
    if text_name in builtin_layout_names():
        res = resources.files(_BUILTIN_PACKAGE) / f"{text_name}.toml"
        return parse_native(res.read_text(encoding="utf-8"), f"{text_name}.toml", text_name)
    path = Path(name_or_path)
    if not path.is_file():
        raise LayoutError(text_name, "no such layout",
                          expected="a built-in name (" + ", ".join(builtin_layout_names())
                          + ") or a path to a .toml or .layout file")
    if path.suffix not in (".toml", ".layout"):
        raise LayoutError(str(path), f"unknown layout format {path.suffix!r}",
                          expected="a .toml (hrtml) or .layout (Overcooked-AI) file")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise LayoutError(str(path), f"the file is {size} bytes",
                              expected=f"a layout file of at most {MAX_FILE_BYTES} bytes")
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise LayoutError(str(path), f"cannot read the file: {exc}") from None
    return parse_layout(text, str(path), allow_unsolvable=allow_unsolvable)
