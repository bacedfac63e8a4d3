"""A decoder that writes JSON by following a schema, asking the model only at its choices.

Where the schema leaves no choice (keys, punctuation, a const) the text is fed to the
model as a batch, which costs a fraction of sampling it token by token; where it does
(an enum, whether an array goes on, the words of a string) the model's next-token
logits decide, restricted to what the schema admits. So every answer is admitted by
the schema (`hrtml_core.reasoning.schemas`) by construction, and a decision between
labels (a query type, a subtask id) is a one-token comparison of their scores.

The model is reached through :class:`Engine`: ``tokenize`` (no BOS), ``feed`` (evaluate
tokens after the current position), ``logits`` (next-token scores after the last token
fed) and ``pieces`` (every token's text, "" for special tokens). The ``local`` backend
implements it over llama.cpp; the tests use a random one.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from hrtml_core.errors import HrtmlError

_CLOSERS = ",]} \n"


class Engine(Protocol):
    def tokenize(self, text: str) -> list[int]: ...
    def feed(self, tokens: list[int]) -> None: ...
    def logits(self) -> np.ndarray: ...
    def pieces(self) -> list[str]: ...


class DecodeError(HrtmlError):
    """The decoder ran out of time or tokens, or met a schema it cannot follow."""


class _Peeked(Exception):
    def __init__(self, logits: np.ndarray) -> None:
        self.logits = logits


@dataclass
class Vocab:
    """What the decoder needs to know about every token, computed once per model."""

    pieces: list[str]
    safe: np.ndarray = field(init=False)
    """Tokens that may appear inside a JSON string: printable, no quote or backslash."""
    starts: dict[str, np.ndarray] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self.safe = np.array([bool(p) and '"' not in p and "\\" not in p
                              and all(c >= " " and c != "\ufffd" for c in p)
                              for p in self.pieces])
        self.nonblank = self.safe & np.array([bool(p.strip()) for p in self.pieces])

    def starting(self, char: str) -> np.ndarray:
        """Tokens whose text starts with `char` (so ``,`` includes ``", "``-like merges)."""
        if char not in self.starts:
            self.starts[char] = np.array([p[:1] == char for p in self.pieces])
        return self.starts[char]


class Decoder:
    """Writes one JSON value admitted by a schema; greedy, or sampled at a temperature."""

    def __init__(self, engine: Engine, vocab: Vocab, *, temperature: float = 0.0,
                 seed: int = 0, max_tokens: int = 512, deadline: float | None = None,
                 sentence: bool = True, calibration: np.ndarray | None = None) -> None:
        self.engine = engine
        self.calibration = calibration
        """Scores subtracted from the first decision's (a label prior: see ``peek``)."""
        self.vocab = vocab
        self.temperature = temperature
        self.rng = np.random.default_rng(seed)
        self.max_tokens = max_tokens
        self.deadline = deadline
        self.sentence = sentence
        """Strings end after their first sentence (every text field asks for one)."""
        self.out: list[str] = []
        self.pending = ""
        self.fed = 0
        """Tokens fed for the answer (forced and chosen)."""
        self.chosen = 0
        """Tokens the model chose (the rest were forced by the schema)."""
        self.forced = 0
        """Forced tokens read before a choice (forced text after the last one is not)."""
        self.looks = 0
        """Times the model's next-token scores were asked for (one per decision)."""
        self.shares: list[float] = []
        """Per choice between options: the picked token's share of the candidates'
        probability (1.0: no doubt). The first is a classification's confidence."""
        self._quote = engine.tokenize('"')
        self._peeking = False
        self._held: list[int] = []
        """Chosen tokens not read yet (read with the next forced text)."""

    # --------------------------------------------------------- plumbing --
    def decode(self, schema: dict[str, Any]) -> str:
        self.value(schema)
        return "".join(self.out) + self.pending

    def peek(self, schema: dict[str, Any]) -> np.ndarray:
        """The model's scores at the first decision the schema leaves to it (the forced
        text before it is fed). Read after a prompt without the message, they are the
        model's prior over the labels, which ``calibration`` takes out of a real call's
        (contextual calibration: a small model otherwise picks the same label for most
        messages)."""
        self._peeking = True
        try:
            self.value(schema)
        except _Peeked as peeked:
            return peeked.logits
        finally:
            self._peeking = False
        raise DecodeError("the schema leaves the model no decision")

    def force(self, text: str) -> None:
        self.pending += text

    def _flush(self) -> np.ndarray:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise DecodeError(f"decoding stopped at the deadline ({self.fed} tokens)")
        if self.fed > self.max_tokens:
            raise DecodeError(f"the answer passed {self.max_tokens} tokens")
        tokens, self._held = self._held, []
        if self.pending:
            forced = self.engine.tokenize(self.pending)
            tokens += forced
            self.fed += len(forced)
            self.forced += len(forced)
            self.out.append(self.pending)
            self.pending = ""
        self.engine.feed(tokens)  # the chosen token and the forced text after it: one pass
        logits = self.engine.logits()
        if self.looks == 0 and self.calibration is not None:
            logits = logits - self.calibration
        self.looks += 1
        if self._peeking:
            raise _Peeked(logits)
        return logits

    def _take(self, token: int) -> None:
        """Write a chosen token; it is read with the forced text that follows it, at the
        next decision (a model pass per decision, not two)."""
        self._held.append(token)
        self.fed += 1
        self.chosen += 1
        self.out.append(self.vocab.pieces[token])

    def _pick(self, scores: np.ndarray) -> int:
        """Index of the best of `scores` (sampled at the temperature, when above 0)."""
        if self.temperature <= 0 or len(scores) == 1:
            return int(np.argmax(scores))
        z = (scores - scores.max()) / self.temperature
        p = np.exp(z)
        return int(self.rng.choice(len(scores), p=p / p.sum()))

    def _best(self, logits: np.ndarray, mask: np.ndarray) -> float:
        return float(logits[mask].max()) if mask.any() else -np.inf

    # ----------------------------------------------------------- values --
    def value(self, schema: dict[str, Any]) -> None:
        if "const" in schema:
            self.force(_dump(schema["const"]))
        elif "enum" in schema:
            self.choose([_dump(v) for v in schema["enum"]])
        elif "anyOf" in schema:
            self.branches(schema["anyOf"])
        elif schema.get("type") == "object":
            self.force("{")
            self.properties(list(schema["properties"].items()), leading=True)
        elif schema.get("type") == "array":
            self.array(schema)
        elif schema.get("type") == "string":
            self.string(schema.get("maxLength", 200), blank_ok="pattern" not in schema)
        else:
            raise DecodeError(f"the decoder cannot follow this schema: {schema!r}")

    def properties(self, props: list[tuple[str, dict[str, Any]]], leading: bool) -> None:
        """The rest of an object (its `{` already written), closing it; `leading`: the
        first of these keys is the object's first."""
        for i, (key, sub) in enumerate(props):
            self.force(("" if i == 0 and leading else ", ") + f'"{key}": ')
            self.value(sub)
        self.force("}")

    def branches(self, branches: list[dict[str, Any]]) -> None:
        """``anyOf`` objects told apart by leading properties: choose those, then go on."""
        if not all(b.get("type") == "object" for b in branches):
            raise DecodeError("anyOf branches must be objects")
        self.force("{")
        alive = branches
        done: list[tuple[str, dict[str, Any]]] = []
        while len(alive) > 1:
            keys = {list(b["properties"])[len(done)] for b in alive}
            if len(keys) != 1:
                raise DecodeError(f"anyOf branches disagree on a key: {sorted(keys)}")
            key = keys.pop()
            subs = [b["properties"][key] for b in alive]
            self.force(("" if not done else ", ") + f'"{key}": ')
            if all(s == subs[0] for s in subs):
                self.value(subs[0])
                done.append((key, subs[0]))
                continue
            options: list[str] = []
            for s in subs:
                values = [s["const"]] if "const" in s else s.get("enum")
                if values is None:
                    raise DecodeError(f"anyOf branches differ on {key!r} beyond const/enum")
                options += [_dump(v) for v in values if _dump(v) not in options]
            picked = self.choose(options)
            alive = [b for b, s in zip(alive, subs, strict=True)
                     if picked in ([_dump(s["const"])] if "const" in s
                                   else [_dump(v) for v in s["enum"]])]
            done.append((key, subs[0]))
        self.properties(list(alive[0]["properties"].items())[len(done):], leading=not done)

    def choose(self, options: list[str]) -> str:
        """One of `options` (JSON texts), token by token through their common prefixes."""
        if len(options) == 1:
            self.force(options[0])
            return options[0]
        seqs = {o: self.engine.tokenize(o) for o in options}
        prefix: list[int] = []
        alive = list(options)
        while True:
            ended = [o for o in alive if len(seqs[o]) == len(prefix)]
            nexts = sorted({seqs[o][len(prefix)] for o in alive if len(seqs[o]) > len(prefix)})
            if not nexts:
                picked = ended[0]
                break
            if len(nexts) == 1 and not ended:
                token = nexts[0]
                self.force(self.vocab.pieces[token])
            else:
                logits = self._flush()
                scores = [float(logits[t]) for t in nexts]
                if ended:  # an option that is a prefix of others: stop if a closer wins
                    closers = np.zeros(len(self.vocab.pieces), dtype=bool)
                    for c in _CLOSERS:
                        closers |= self.vocab.starting(c)
                    scores.append(self._best(logits, closers))
                k = self._pick(np.array(scores))
                p = np.exp(np.array(scores) - max(scores))
                self.shares.append(float(p[k] / p.sum()))
                if k == len(nexts):
                    picked = ended[0]
                    break
                token = nexts[k]
                self._take(token)
            prefix.append(token)
            alive = [o for o in alive if seqs[o][:len(prefix)] == prefix]
        return picked

    def array(self, schema: dict[str, Any]) -> None:
        self.force("[")
        if "prefixItems" in schema:
            for i, sub in enumerate(schema["prefixItems"]):
                if i:
                    self.force(", ")
                self.value(sub)
            self.force("]")
            return
        least, most = schema.get("minItems", 0), schema.get("maxItems", 8)
        n = 0
        while n < most:
            if n >= least and not self._goes_on(schema["items"], first=n == 0):
                break
            if n:
                self.force(", ")
            self.value(schema["items"])
            n += 1
        self.force("]")

    def _goes_on(self, items: dict[str, Any], first: bool) -> bool:
        logits = self._flush()
        stop = self._best(logits, self.vocab.starting("]"))
        if first:
            starts = {_dump(v)[:1] for v in _values(items)} or {_first_char(items)}
            go = max(self._best(logits, self.vocab.starting(c)) for c in starts)
        else:
            go = self._best(logits, self.vocab.starting(","))
        return self._pick(np.array([stop, go])) == 1

    def string(self, max_length: int, blank_ok: bool = True) -> None:
        """A string, token by token; not blank unless `blank_ok` (the schema's ``\\S``)."""
        self.force('"')
        written = 0
        seen = ""
        quote = self._quote[0] if len(self._quote) == 1 else None
        while written < max_length:
            logits = self._flush()
            masked = np.where(self.vocab.safe, logits, -np.inf)
            close = float(logits[quote]) if quote is not None else -np.inf
            best = int(np.argmax(masked)) if self.temperature <= 0 else self._sample(masked)
            blank = not blank_ok and not seen.strip()
            if blank:
                close = -np.inf  # not yet: the text must not be blank
                if written >= max_length // 2:  # room left for any one piece
                    masked = np.where(self.vocab.nonblank, masked, -np.inf)
                    best = int(np.argmax(masked))
            if close >= masked[best] or not np.isfinite(masked[best]):
                break
            piece = self.vocab.pieces[best]
            if written + len(piece) > max_length and not blank:
                break
            seen += piece
            self._take(best)
            written += len(piece)
            if self.sentence and written >= 8 and piece.rstrip()[-1:] in ".!?":
                break  # one sentence: small models otherwise say it again and again
        self.force('"')

    def _sample(self, masked: np.ndarray) -> int:
        top = np.argsort(masked)[-20:]
        return int(top[self._pick(masked[top])])


def _dump(value: Any) -> str:
    return json.dumps(value, separators=(", ", ": "))


def _values(schema: dict[str, Any]) -> list[Any]:
    if "const" in schema:
        return [schema["const"]]
    return list(schema.get("enum", []))


def _first_char(schema: dict[str, Any]) -> str:
    kind = schema.get("type")
    if kind == "object" or "anyOf" in schema:
        return "{"
    return {"array": "[", "string": '"'}.get(kind or "", "{")


__all__ = ["DecodeError", "Decoder", "Engine", "Vocab"]
