"""Reading a GGUF file's header without llama.cpp: is it a model, and how big.

``--llm local:PATH`` with a file that is not a GGUF model is refused before anything runs
(the magic bytes), and the parameter count (the sum of the tensor sizes listed in the
header) picks the prompt set: models under about a billion parameters get ``small``.
Only the header is read (metadata and tensor list, a few MB), never the weights.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from hrtml_core.errors import HrtmlError

MAGIC = b"GGUF"
SMALL_MODEL_PARAMS = 1_000_000_000
"""Below this many parameters the ``small`` prompt set is the default."""

_SCALARS = {0: "B", 1: "b", 2: "H", 3: "h", 4: "I", 5: "i", 6: "f", 7: "?", 10: "Q", 11: "q",
            12: "d"}
_STRING, _ARRAY = 8, 9


class NotAModelError(HrtmlError):
    """A file given as a model that is not a GGUF model (or is truncated)."""


@dataclass(frozen=True)
class GgufInfo:
    path: Path
    version: int
    parameters: int
    architecture: str
    name: str

    @property
    def small(self) -> bool:
        return self.parameters < SMALL_MODEL_PARAMS


def _read(f: BinaryIO, fmt: str) -> tuple:
    size = struct.calcsize("<" + fmt)
    data = f.read(size)
    if len(data) != size:
        raise EOFError
    return struct.unpack("<" + fmt, data)


def _string(f: BinaryIO) -> str:
    (n,) = _read(f, "Q")
    data = f.read(n)
    if len(data) != n:
        raise EOFError
    return data.decode("utf-8", errors="replace")


def _value(f: BinaryIO, kind: int) -> object:
    if kind == _STRING:
        return _string(f)
    if kind == _ARRAY:
        inner, count = _read(f, "IQ")
        if inner in _SCALARS:  # skipped in one read: token scores, types...
            f.seek(struct.calcsize("<" + _SCALARS[inner]) * count, 1)
            return None
        for _ in range(count):
            _value(f, inner)
        return None
    if kind not in _SCALARS:
        raise ValueError(f"unknown metadata type {kind}")
    return _read(f, _SCALARS[kind])[0]


def read_gguf(path: str | Path) -> GgufInfo:
    """The header of a GGUF file; :class:`NotAModelError` when it is not one."""
    p = Path(path).expanduser()
    if not p.is_file():
        raise NotAModelError(f"{p}: no such model file")
    try:
        with p.open("rb") as f:
            if f.read(4) != MAGIC:
                raise NotAModelError(f"{p}: not a GGUF model file (a local model is a .gguf "
                                     "file, e.g. from huggingface.co, quantised for "
                                     "llama.cpp)")
            (version,) = _read(f, "I")
            n_tensors, n_kv = _read(f, "QQ") if version >= 2 else _read(f, "II")
            meta: dict[str, object] = {}
            for _ in range(n_kv):
                key = _string(f)
                (kind,) = _read(f, "I")
                meta[key] = _value(f, kind)
            params = 0
            for _ in range(n_tensors):
                _string(f)
                (dims,) = _read(f, "I")
                shape = _read(f, "Q" * dims)
                _read(f, "IQ")
                count = 1
                for d in shape:
                    count *= d
                params += count
    except (EOFError, ValueError, UnicodeDecodeError, struct.error) as exc:
        raise NotAModelError(f"{p}: a GGUF header that cannot be read ({exc or 'truncated'})"
                             ) from None
    except OSError as exc:
        raise NotAModelError(f"{p}: cannot read it: {exc}") from None
    return GgufInfo(path=p, version=version, parameters=params,
                    architecture=str(meta.get("general.architecture", "")),
                    name=str(meta.get("general.name", p.stem)))


__all__ = ["SMALL_MODEL_PARAMS", "GgufInfo", "NotAModelError", "read_gguf"]
