"""LLM call figures: latency, speed and answer quality of a backend, per request kind.

    python bench/llm_bench.py [--llm local] [--n 5] [--layouts easy,medium,...]
                              [--kinds assign,judge_status] [--prompts small] [--cold]
                              [--no-warm] [--json FILE]

For each layout and request kind, `--n` calls go through the full call path a session
uses (`Reasoner`: the backend's prompt set unless `--prompts` names one, pydantic and
game validation, up to 3 attempts within the kind's deadline, then the rules fallback).
The calls of a layout are situations of one trial (`samples.trial_situation`): the
state, the graph and the message change from call to call, the kitchen does not, as in
a session. Kinds are interleaved (call i of every kind, then call i+1), so a kind's
warm prefix has to survive the other kinds' calls. Before a layout's first call the
backend is warmed for it as a session's start does (`Reasoner.warm`: the local backend
reads every template's static part), timed apart; `--no-warm` skips that (the first call
of each kind then reads its static part). `--cold` turns the local backend's warm prefix
off altogether (every call reads its whole prompt). Per kind:

- first: the latency of the first call of the kind on the first layout;
- p50 / p90 / p95 latency of the other calls (retries included, as the game waits for it);
- tokens per second: output tokens / time over all calls of the kind (prompt
  processing included, so it is what the game gets, not the decoder's peak);
- prompt tokens per call, and of them read (evaluated) per call, first call excluded
  (the local backend reports them; other backends: the whole prompt), output tokens
  (forced by the schema and chosen), attempts per call (means);
- for the local backend, where a later call's time goes: seconds reading the prompt and
  writing the answer, answer tokens forced (read before a choice) and chosen, and how
  many times the model's scores were looked at (decisions);
- valid: the share of calls answered validly by the backend itself (no fallback),
  and first: the share valid at the first attempt.

The model is loaded before timing (its load time is printed). The machine's load
average is printed before and after: other work on the 2 cores slows llama.cpp a
lot, so compare figures taken on a quiet machine. Nothing asserts on a timing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_core.errors import HrtmlError
from hrtml_core.plugins import get_plugin_manager
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import RequestKind
from hrtml_core.reasoning.samples import base_situation, trial_situation
from hrtml_core.reasoning.select import choose, renderer_for, resolve_backend

LAYOUTS = "easy,medium"


def percentile(values: list[float], q: float) -> float:
    """Nearest-rank percentile (q in 0..100) of a non-empty list."""
    s = sorted(values)
    k = max(0, min(len(s) - 1, round(q / 100 * len(s) + 0.5) - 1))
    return s[k]


def _mean(values) -> float | None:
    values = list(values)
    return round(statistics.mean(values), 3) if values else None


def _model_of(backend):
    """The object that loads the model and counts what it read (local, or routed over it)."""
    inner = getattr(backend, "model", None)
    return inner if inner is not None and not callable(inner) else backend


def run(llm: str, n: int, layouts: list[str], kinds: list[RequestKind],
        prompts: str | None = None, cold: bool = False, warm: bool = True) -> dict:
    pm = get_plugin_manager()
    choice = choose(llm, pm)
    backend = resolve_backend(choice, pm)
    counter = _model_of(backend)
    if cold and hasattr(counter, "warm_prefix"):
        counter.warm_prefix = False
    t = time.perf_counter()
    backend.check_ready()  # loads a local model outside the timings
    load_s = time.perf_counter() - t
    rules = pm.registry("llm_backend").get("rules")()
    render = renderer_for(prompts, backend, pm) or renderer_for("default", backend, pm)
    reasoner = Reasoner(backend, fallback=rules, render=render)
    calls: dict[RequestKind, list] = {k: [] for k in kinds}
    warming = []
    try:
        for layout in layouts:
            if warm:  # what a session does at its start (Session.start)
                before = len(getattr(counter, "warmed", ()))
                t = time.perf_counter()
                reasoner.warm(base_situation(layout))
                done = list(getattr(counter, "warmed", ()))[before:]
                warming.append({"layout": layout, "s": round(time.perf_counter() - t, 2),
                                "read": sum(w.read for w in done),
                                "templates": len(done)})
                print(f"  warm {layout}: {warming[-1]}", file=sys.stderr, flush=True)
            for i in range(n):
                for kind in kinds:
                    before = len(getattr(counter, "usage", ()))
                    rec = reasoner.call(kind, trial_situation(kind, layout, i)).record
                    usage = list(getattr(counter, "usage", ()))[before:]
                    read = sum(u.evaluated for _, u in usage) if usage else rec.tokens_in
                    calls[kind].append((rec, read, usage))
                    print(f"  {kind.value:<17} {layout:<16} {rec.latency_ms:>8.0f} ms  "
                          f"{rec.tokens_in:>5} in {read:>5} read {rec.tokens_out:<4} out  "
                          f"{rec.attempts} attempt(s)  {rec.backend}  "
                          f"{'fallback: ' + rec.error[:90] if rec.fallback else 'ok'}",
                          file=sys.stderr, flush=True)
    finally:
        reasoner.close()
    rows = []
    for kind, done in calls.items():
        recs = [r for r, _, _ in done]
        later = [u for _, _, us in done[1:] or done for _, u in us]
        rest = recs[1:] or recs
        lat = [c.latency_ms for c in rest]
        out_tokens = sum(c.tokens_out for c in recs)
        total_ms = sum(c.latency_ms for c in recs)
        rows.append({
            "kind": kind.value,
            "n": len(recs),
            "first_ms": round(recs[0].latency_ms, 1),
            "p50_ms": round(statistics.median(lat), 1),
            "p90_ms": round(percentile(lat, 90), 1),
            "p95_ms": round(percentile(lat, 95), 1),
            "tokens_per_s": round(out_tokens / (total_ms / 1000), 1) if total_ms else 0.0,
            "tokens_in_mean": round(statistics.mean(c.tokens_in for c in recs), 1),
            "read_first": done[0][1],
            "read_mean": round(statistics.mean(r for _, r, _ in done[1:] or done), 1),
            # Where a later call's time goes (means per attempt, the local backend only).
            "read_s": _mean(u.read_s for u in later if hasattr(u, "read_s")),
            "forced_mean": _mean(u.forced for u in later if hasattr(u, "forced")),
            "chosen_mean": _mean(u.chosen for u in later if hasattr(u, "chosen")),
            "choices_mean": _mean(u.choices for u in later if hasattr(u, "choices")),
            "decode_s": _mean(u.decode_s for u in later if hasattr(u, "decode_s")),
            "tokens_out_mean": round(out_tokens / len(recs), 1),
            "attempts_mean": round(statistics.mean(c.attempts for c in recs), 2),
            "valid_share": round(sum(not c.fallback for c in recs) / len(recs), 2),
            "first_attempt_share": round(
                sum(not c.fallback and c.attempts == 1 for c in recs) / len(recs), 2),
            "answered_by": sorted({c.backend for c in recs}),
            "outcomes": sorted({c.outcome for c in recs}),
        })
    return {"backend": choice.describe(), "load_s": round(load_s, 2), "cold": cold,
            "warm": warming, "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--llm", default="local", help="a --llm value (default: local)")
    parser.add_argument("--n", type=int, default=5, help="calls per kind (default 5)")
    parser.add_argument("--layouts", default=LAYOUTS, help="comma-separated layouts to cycle")
    parser.add_argument("--kinds", default=",".join(k.value for k in RequestKind),
                        help="comma-separated request kinds")
    parser.add_argument("--prompts", help="a prompt set (default: the backend's own)")
    parser.add_argument("--cold", action="store_true",
                        help="no warm prefix: every call reads its whole prompt")
    parser.add_argument("--no-warm", action="store_true",
                        help="no warming at a layout's start (Reasoner.warm)")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args()
    kinds = [RequestKind(k) for k in args.kinds.split(",") if k]
    load_before = os.getloadavg()
    start = time.perf_counter()
    result = run(args.llm, args.n, args.layouts.split(","), kinds, args.prompts, args.cold,
                 warm=not args.no_warm)
    result["wall_s"] = round(time.perf_counter() - start, 1)
    result["loadavg_before"] = [round(x, 2) for x in load_before]
    result["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    result["cpus"] = os.cpu_count()

    print(f"backend {result['backend']}; model load {result['load_s']} s; "
          f"{args.n} calls per kind and layout; prompts {args.prompts or 'own'}"
          f"{'; cold (no warm prefix)' if args.cold else ''}"
          f"{'; no warming at the start' if args.no_warm else ''}; {result['wall_s']} s in all")
    print(f"load average before {result['loadavg_before']}, after {result['loadavg_after']} "
          f"({result['cpus']} CPUs)")
    for w in result["warm"]:
        print(f"warmed at the start of {w['layout']}: {w['templates']} templates, "
              f"{w['read']} prompt tokens read, {w['s']} s")
    head = (f"{'kind':<17} {'1st ms':>7} {'p50 ms':>7} {'p90 ms':>7} {'p95 ms':>7} {'in':>5} "
            f"{'read1':>5} {'read':>5} {'out':>4} {'tries':>5} {'valid':>6}")
    print(head)
    print("-" * len(head))
    for r in result["rows"]:
        print(f"{r['kind']:<17} {r['first_ms']:>7.0f} {r['p50_ms']:>7.0f} {r['p90_ms']:>7.0f} "
              f"{r['p95_ms']:>7.0f} "
              f"{r['tokens_in_mean']:>5.0f} {r['read_first']:>5} {r['read_mean']:>5.0f} "
              f"{r['tokens_out_mean']:>4.0f} {r['attempts_mean']:>5.2f} "
              f"{r['valid_share']:>6.0%}")
    if any(r["read_s"] is not None for r in result["rows"]):
        print("\nwhere a later call's time goes (means per attempt): prompt read, answer "
              "written; answer tokens forced (read before a choice) and chosen, decisions")
        print(f"{'kind':<17} {'read s':>7} {'write s':>7} {'forced':>6} {'chosen':>6} "
              f"{'looks':>5}")
        for r in result["rows"]:
            if r["read_s"] is not None:
                print(f"{r['kind']:<17} {r['read_s']:>7.2f} {r['decode_s']:>7.2f} "
                      f"{r['forced_mean']:>6.0f} {r['chosen_mean']:>6.0f} "
                      f"{r['choices_mean']:>5.0f}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    try:
        main()
    except HrtmlError as exc:  # a bad --llm or layout, a missing model: said, not a traceback
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
