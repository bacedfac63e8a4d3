"""LLM call figures: latency, speed and answer quality of a backend, per request kind.

    python bench/llm_bench.py [--llm local] [--n 5] [--layouts easy,medium,hard,...]
                              [--kinds assign,judge_status] [--json FILE]

For each request kind, `--n` calls go through the full call path a session uses
(`Reasoner`: the default prompt set, pydantic and game validation, up to 3 attempts
within the kind's deadline, then the rules fallback). Call i uses layout i of
`--layouts` (cycling) and, for revise, query type 1, 2, 3 in turn, so the prompts
differ from call to call. Per kind it prints:

- p50 / p95 latency of the whole call (retries included, as the game waits for it);
- tokens per second: output tokens / time over all calls of the kind (prompt
  processing included, so it is what the game gets, not the decoder's peak);
- prompt and output tokens per call (means), attempts per call (mean);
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

from hrtml_core.plugins import get_plugin_manager
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.prompts import make_renderer
from hrtml_core.reasoning.requests import RequestKind
from hrtml_core.reasoning.samples import sample_situation
from hrtml_core.reasoning.select import choose, resolve_backend

LAYOUTS = "easy,medium,hard,cramped_room,counter_circuit"


def percentile(values: list[float], q: float) -> float:
    """Nearest-rank percentile (q in 0..100) of a non-empty list."""
    s = sorted(values)
    k = max(0, min(len(s) - 1, round(q / 100 * len(s) + 0.5) - 1))
    return s[k]


def run(llm: str, n: int, layouts: list[str], kinds: list[RequestKind]) -> dict:
    pm = get_plugin_manager()
    choice = choose(llm, pm)
    backend = resolve_backend(choice, pm)
    load_s = 0.0
    if hasattr(backend, "model"):  # load the model outside the timings
        t = time.perf_counter()
        backend.model()
        load_s = time.perf_counter() - t
    rules = pm.registry("llm_backend").get("rules")()
    reasoner = Reasoner(backend, fallback=rules, render=make_renderer(None, pm))
    rows = []
    try:
        for kind in kinds:
            calls = []
            for i in range(n):
                layout = layouts[i % len(layouts)]
                situation = sample_situation(kind, layout, query_type=1 + i % 3)
                rec = reasoner.call(kind, situation).record
                calls.append(rec)
                print(f"  {kind.value:<17} {layout:<16} {rec.latency_ms:>8.0f} ms  "
                      f"{rec.tokens_in:>5}+{rec.tokens_out:<4} tokens  {rec.attempts} attempt(s)  "
                      f"{'fallback: ' + rec.error[:90] if rec.fallback else 'ok'}",
                      file=sys.stderr, flush=True)
            lat = [c.latency_ms for c in calls]
            out_tokens = sum(c.tokens_out for c in calls)
            rows.append({
                "kind": kind.value,
                "n": n,
                "p50_ms": round(statistics.median(lat), 1),
                "p95_ms": round(percentile(lat, 95), 1),
                "tokens_per_s": round(out_tokens / (sum(lat) / 1000), 1) if sum(lat) else 0.0,
                "tokens_in_mean": round(statistics.mean(c.tokens_in for c in calls), 1),
                "tokens_out_mean": round(out_tokens / n, 1),
                "attempts_mean": round(statistics.mean(c.attempts for c in calls), 2),
                "valid_share": round(sum(not c.fallback for c in calls) / n, 2),
                "first_attempt_share": round(
                    sum(not c.fallback and c.attempts == 1 for c in calls) / n, 2),
                "outcomes": sorted({c.outcome for c in calls}),
            })
    finally:
        reasoner.close()
    return {"backend": choice.describe(), "load_s": round(load_s, 2), "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--llm", default="local", help="a --llm value (default: local)")
    parser.add_argument("--n", type=int, default=5, help="calls per kind (default 5)")
    parser.add_argument("--layouts", default=LAYOUTS, help="comma-separated layouts to cycle")
    parser.add_argument("--kinds", default=",".join(k.value for k in RequestKind),
                        help="comma-separated request kinds")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args()
    kinds = [RequestKind(k) for k in args.kinds.split(",") if k]
    load_before = os.getloadavg()
    start = time.perf_counter()
    result = run(args.llm, args.n, args.layouts.split(","), kinds)
    result["wall_s"] = round(time.perf_counter() - start, 1)
    result["loadavg_before"] = [round(x, 2) for x in load_before]
    result["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    result["cpus"] = os.cpu_count()

    print(f"backend {result['backend']}; model load {result['load_s']} s; "
          f"{args.n} calls per kind; {result['wall_s']} s in all")
    print(f"load average before {result['loadavg_before']}, after {result['loadavg_after']} "
          f"({result['cpus']} CPUs)")
    head = (f"{'kind':<17} {'p50 ms':>8} {'p95 ms':>8} {'tok/s':>6} {'in':>6} {'out':>5} "
            f"{'tries':>5} {'valid':>6} {'first':>6}")
    print(head)
    print("-" * len(head))
    for r in result["rows"]:
        print(f"{r['kind']:<17} {r['p50_ms']:>8.0f} {r['p95_ms']:>8.0f} {r['tokens_per_s']:>6.1f} "
              f"{r['tokens_in_mean']:>6.0f} {r['tokens_out_mean']:>5.0f} "
              f"{r['attempts_mean']:>5.2f} {r['valid_share']:>6.0%} "
              f"{r['first_attempt_share']:>6.0%}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
