"""llama.cpp under the guided decoder, with a warm prompt prefix per kind of request.

A prompt is ordered from what never changes in a trial (instructions, the kitchen) to
what does (the state, the graph, the message); the prompt set says where the static part
ends (``Messages.static``). After the static part of a kind has been read once (at the
start of a trial, :meth:`LlamaEngine.warm`, or at its first call), its KV cache is saved
(a few MB: ``llama_state_seq_get_data``); a later call of that kind restores it
(milliseconds) and reads only its new tokens. Each kind's last prompt is saved too, and a
call restores whichever saved state shares the longest prefix with its prompt: prompts
put the plan's steps (changed only by a revision) before its statuses, so a call whose
plan did not change reads only the statuses, the chefs and the message. ``stats`` counts
what was read.

Everything here runs under the model's lock (one llama.cpp context, one caller at a time).
"""

from __future__ import annotations

import ctypes
import os
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

SENTINEL = "\u2063\u2063static\u2063\u2063"
"""Marks the end of the static part while the chat template renders (then removed)."""
MAX_SAVED = 20
"""Saved states kept (two per template, its static part and its last prompt: 8 templates
in a prompt set), least recently used dropped."""
LAST = "/last"
"""Suffix of the key under which a kind's last whole prompt is saved."""


@dataclass
class Saved:
    tokens: list[int]
    state: bytes


@dataclass
class Prompt:
    """A prompt's tokens and where it may be cut: the segments it is always read in."""

    tokens: list[int]
    cuts: list[int]
    """Canonical segment ends (ascending, inside the prompt): message ends in the static
    part, the static part's end, the structure part's end."""
    static: int = 0
    """Tokens of the static part (0: not known)."""


@dataclass
class PromptStats:
    """Per call: tokens in the prompt, read now, reused (restored or still in the context)."""

    prompt: int = 0
    evaluated: int = 0
    restored: bool = False
    read_s: float = 0.0
    """Seconds spent bringing the context to the prompt (restore and reading)."""
    forced: int = 0
    """Answer tokens the schema forced and the model read (text after the last choice
    is never read)."""
    chosen: int = 0
    """Answer tokens the model chose (one evaluation each)."""
    choices: int = 0
    """Decisions the model made (each one evaluation of the logits)."""
    decode_s: float = 0.0
    """Seconds spent writing the answer (forced reads, choices)."""


def threads_now(most: int) -> int:
    """Threads for a call, from the machine's load now: `most` when as many cores are
    idle, else 1. llama.cpp's threads meet at a barrier after every layer, so on cores
    other work keeps busy a second thread waits for its turn at each one: measured here
    with both cores taken by others, a chosen token took 110 ms with 2 threads and 22 ms
    with 1, and 300 prompt tokens 5.6 s against 3.1 s (bench/README.md)."""
    try:
        load = os.getloadavg()[0]
    except OSError:
        return most
    cpus = os.cpu_count() or 1
    return most if load < cpus - 0.5 else 1


def _lcp(a: Any, b: list[int]) -> int:
    n = min(len(a), len(b))
    for i in range(n):
        if int(a[i]) != b[i]:
            return i
    return n


class LlamaEngine:
    """The decoder's :class:`~hrtml_plugins.llm_backends.guided.Engine` over one model."""

    def __init__(self, model: Any) -> None:
        import llama_cpp

        self.llama_cpp = llama_cpp
        self.model = model
        self._pieces: list[str] | None = None
        self._saved: OrderedDict[str, Saved] = OrderedDict()
        self.keep_last = True
        """Also save each kind's last whole prompt (a later call may share more of it)."""
        self.formatter = self._formatter()

    # ------------------------------------------------------- Engine API --
    def tokenize(self, text: str) -> list[int]:
        return self.model.tokenize(text.encode("utf-8"), add_bos=False, special=False)

    def feed(self, tokens: list[int]) -> None:
        if tokens:
            self.model.eval(tokens)

    def logits(self) -> np.ndarray:
        ptr = self.llama_cpp.llama_get_logits_ith(self.model.ctx, -1)
        return np.ctypeslib.as_array(ptr, shape=(self.model.n_vocab(),)).copy()

    def pieces(self) -> list[str]:
        if self._pieces is None:
            self._pieces = [self.model.detokenize([i]).decode("utf-8", errors="replace")
                            for i in range(self.model.n_vocab())]
        return self._pieces

    # ---------------------------------------------------------- prompts --
    def _formatter(self) -> Any:
        template = self.model.metadata.get("tokenizer.chat_template")
        if not template:
            return None
        from llama_cpp.llama_chat_format import Jinja2ChatFormatter

        def text(token: int) -> str:
            return self.model._model.token_get_text(token) if token != -1 else ""

        return Jinja2ChatFormatter(template=template, eos_token=text(self.model.token_eos()),
                                   bos_token=text(self.model.token_bos()))

    def render(self, messages: list[dict[str, str]], cuts: list[tuple[int, int]]
               ) -> tuple[str, list[int]]:
        """The prompt text for `messages`, and where each of `cuts` (message, character,
        in order) falls in it (characters)."""
        marked = [dict(m) for m in messages]
        for i, at in sorted(cuts, reverse=True):
            if i < len(marked):
                content = marked[i]["content"]
                marked[i]["content"] = content[:at] + SENTINEL + content[at:]
        if self.formatter is not None:
            prompt = self.formatter(messages=marked).prompt
        else:
            prompt = "".join(f"{m['role']}: {m['content']}\n" for m in marked) + "assistant: "
        parts = prompt.split(SENTINEL)
        ends = [len("".join(parts[:k + 1])) for k in range(len(parts) - 1)]
        return "".join(parts), ends

    def prompt(self, messages: list[dict[str, str]], static: tuple[int, int] | None,
               structure: tuple[int, int] | None = None,
               more: tuple[tuple[int, int], ...] = ()) -> Prompt:
        """The prompt's tokens and its canonical cuts: the end of each whole message in
        the static part, the static part's end, the structure part's end, and `more`
        (message, character) where the caller needs one (classify: where the message
        starts, which its calibration prompt without the message shares)."""
        ends = [(i, len(m["content"])) for i, m in enumerate(messages)
                if static is not None and i < static[0]]
        marks = sorted({*ends, *(c for c in (static, structure) if c is not None), *more})
        inside = [m for m in marks if m[0] < len(messages)]  # the others: the whole prompt
        text, chars = self.render(messages, inside)
        tokens = self.model.tokenize(text.encode("utf-8"), add_bos=True, special=True)
        at = dict.fromkeys(marks, len(tokens))
        at.update(zip(inside, (self._token_cut(text, c, tokens) for c in chars), strict=True))
        return Prompt(tokens, sorted({c for c in at.values() if 0 < c < len(tokens)}),
                      at[static] if static is not None else 0)

    def _token_cut(self, text: str, chars: int, tokens: list[int]) -> int:
        head = self.model.tokenize(text[:chars].encode("utf-8"), add_bos=True, special=True)
        return _lcp(head, tokens)

    # ------------------------------------------------------ warm prefix --
    def read_prompt(self, prompt: Prompt, key: str) -> PromptStats:
        """Bring the context to the prompt, reading as little as possible; logits follow.

        Of what is in the context and every saved state (the static parts of the kinds,
        each kind's last prompt), the one sharing the longest prefix with the prompt is
        restored, up to the last of the prompt's cuts it covers; the rest is read a
        segment (cut to cut) at a time. So a call whose plan did not change since the
        last call of its kind reads only what follows the plan, and the first call of a
        kind whose static part was warmed (:meth:`warm`) reads only its data.

        Reading always in the same segments, whatever was cached, keeps answers the same
        with and without the cache: llama.cpp's numbers for a token depend a little on
        the batch it was read in (a batch under 64 tokens takes another kernel), enough
        to flip a close choice. The kind's static part is saved under `key` when it is
        not yet.
        """
        began = time.perf_counter()
        tokens = prompt.tokens
        stats = PromptStats(prompt=len(tokens))
        here, stats.restored = self._resume(tokens, prompt.cuts)
        for cut in [*prompt.cuts, len(tokens)]:
            if cut > here:
                self.feed(tokens[here:cut])
                stats.evaluated += cut - here
                here = cut
            if cut == prompt.static and not self._holds(key, tokens[:cut]):
                self._save(key, tokens[:cut])
        if self.keep_last:
            self._save(key + LAST, tokens)
        stats.read_s = time.perf_counter() - began
        return stats

    def warm(self, prompt: Prompt, key: str) -> int:
        """Have a kind's static part read and saved under `key` before its first call
        (from the longest prefix already known: the small set's kinds share their system
        message). Returns the tokens read (0 when it was saved already)."""
        static = prompt.tokens[:prompt.static]
        if not static or self._holds(key, static):
            return 0
        cuts = [c for c in prompt.cuts if c <= prompt.static]
        here, _ = self._resume(static, cuts, whole=True)
        read = 0
        for cut in cuts:
            if cut > here:
                self.feed(static[here:cut])
                read += cut - here
                here = cut
        self._save(key, static)
        return read

    def _holds(self, key: str, tokens: list[int]) -> bool:
        saved = self._saved.get(key)
        return saved is not None and saved.tokens == tokens

    def _resume(self, tokens: list[int], cuts: list[int], whole: bool = False
                ) -> tuple[int, bool]:
        """Bring the context to the longest prefix of `tokens` known (in the context or a
        saved state) that ends at one of `cuts` (before the last token, for its logits,
        unless `whole`). Returns (tokens kept, whether a state was restored)."""
        model = self.model
        here = _lcp(model.input_ids[:model.n_tokens].tolist(), tokens)
        best, shared = None, here
        for name, saved in self._saved.items():
            n = _lcp(saved.tokens, tokens)
            if n > shared:
                best, shared = name, n
        limit = len(tokens) if whole else len(tokens) - 1
        keep = max((c for c in cuts if c <= min(shared, limit)), default=0)
        restored = best is not None and keep > here
        if restored:
            self._restore(self._saved[best])
            self._saved.move_to_end(best)
        self._truncate(keep)
        return keep, restored

    def _truncate(self, n: int) -> None:
        self.model._ctx.kv_cache_seq_rm(0, n, -1)
        self.model.n_tokens = n

    def _save(self, key: str, tokens: list[int]) -> None:
        lc, ctx = self.llama_cpp, self.model.ctx
        size = lc.llama_state_seq_get_size(ctx, 0)
        buf = (ctypes.c_uint8 * size)()
        n = lc.llama_state_seq_get_data(ctx, buf, size, 0)
        self._saved[key] = Saved(list(tokens), ctypes.string_at(buf, n))
        self._saved.move_to_end(key)
        while len(self._saved) > MAX_SAVED:
            self._saved.popitem(last=False)

    def _restore(self, saved: Saved) -> None:
        lc, ctx = self.llama_cpp, self.model.ctx
        self.model._ctx.kv_cache_seq_rm(0, 0, -1)
        buf = (ctypes.c_uint8 * len(saved.state)).from_buffer_copy(saved.state)
        if lc.llama_state_seq_set_data(ctx, buf, len(saved.state), 0) != len(saved.state):
            raise RuntimeError("llama.cpp refused a saved prompt prefix")
        n = len(saved.tokens)
        self.model.input_ids[:n] = saved.tokens
        self.model.n_tokens = n

    def set_threads(self, threads: int) -> None:
        """Threads for the next reads and decisions (llama.cpp keeps the setting)."""
        if threads != getattr(self, "_threads", None):
            self.llama_cpp.llama_set_n_threads(self.model.ctx, threads, threads)
            self._threads = threads

    def forget(self) -> None:
        """Drop the saved prefixes (and what is in the context)."""
        self._saved.clear()
        self._truncate(0)


__all__ = ["LlamaEngine", "Prompt", "PromptStats", "threads_now"]
