"""Query-type accuracy on the labelled phrasing corpus, for several backends side by side.

    python bench/classify_accuracy.py [--llm rules,local,local+rules] [--layout easy]
                                      [--limit N] [--json FILE]

The corpus is tests/data/phrasings.toml (the rules backend's labelled phrasings, which
tests/test_rules_language.py reads): every entry's message is classified once on the
layout's start state with the standard graph, through the full call path (`Reasoner`,
the backend's own prompt set, validation, retries, the rules fallback), as the
Coordinator would; an entry that answers an earlier unclear message gets that message and
the robot's question in the history. Prints, per backend, the accuracy over all entries
and per expected type, the share the model answered itself (not the rules part of a
routed backend, not a fallback) and the mean latency. The corpus was written for the
rules backend (its tests pass on it), so rules are at 100 % by construction: it measures
what a model adds or loses, not how well rules read messages they were not tuned on.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
import tomllib
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_core.plugins import get_plugin_manager
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import Classification, RequestKind
from hrtml_core.reasoning.samples import base_situation
from hrtml_core.reasoning.select import choose, renderer_for, resolve_backend

CORPUS = ROOT / "tests" / "data" / "phrasings.toml"


def corpus() -> list[dict]:
    return tomllib.loads(CORPUS.read_text(encoding="utf-8"))["phrasing"]


def run(llm: str, layout: str, entries: list[dict]) -> dict:
    pm = get_plugin_manager()
    backend = resolve_backend(choose(llm, pm), pm)
    backend.check_ready()
    rules = pm.registry("llm_backend").get("rules")()
    reasoner = Reasoner(backend, fallback=rules, render=renderer_for(None, backend, pm))
    base = base_situation(layout)
    hits: dict[int, list[bool]] = {0: [], 1: [], 2: [], 3: []}
    by_model = fallbacks = 0
    latency = []
    try:
        for entry in entries:
            if entry.get("layouts") and layout not in entry["layouts"]:
                continue
            history = [f"human: {entry['previous']}", "robot: Could you say that another way?"] \
                if "previous" in entry else []
            s = replace(base, message=entry["text"], history=[*history,
                                                               f"human: {entry['text']}"])
            rec = reasoner.call(RequestKind.CLASSIFY, s)
            answer = rec.answer
            assert isinstance(answer, Classification)
            hits[entry["type"]].append(answer.query_type == entry["type"])
            by_model += int(not rec.record.fallback and rec.record.backend != "rules")
            fallbacks += int(rec.record.fallback)
            latency.append(rec.record.latency_ms)
    finally:
        reasoner.close()
    n = sum(len(v) for v in hits.values())
    return {"llm": llm, "layout": layout, "n": n,
            "accuracy": round(sum(sum(v) for v in hits.values()) / n, 3),
            "per_type": {t: round(sum(v) / len(v), 3) if v else None for t, v in hits.items()},
            "model_share": round(by_model / n, 3), "fallbacks": fallbacks,
            "latency_ms_mean": round(statistics.mean(latency), 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--llm", default="rules,local,local+rules")
    parser.add_argument("--layout", default="easy")
    parser.add_argument("--limit", type=int, default=0, help="only the first N entries")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    entries = corpus()[:args.limit or None]
    load = os.getloadavg()
    start = time.perf_counter()
    rows = [run(llm, args.layout, entries) for llm in args.llm.split(",") if llm]
    print(f"{len(entries)} corpus entries on {args.layout}; {time.perf_counter() - start:.0f} s;"
          f" load average before {[round(x, 2) for x in load]}, after "
          f"{[round(x, 2) for x in os.getloadavg()]} ({os.cpu_count()} CPUs)")
    print(f"{'backend':<14} {'n':>4} {'acc':>6} {'type0':>6} {'type1':>6} {'type2':>6} "
          f"{'type3':>6} {'model':>6} {'fallb':>5} {'ms':>6}")
    for r in rows:
        t = r["per_type"]
        print(f"{r['llm']:<14} {r['n']:>4} {r['accuracy']:>6.1%} "
              + " ".join(f"{t[k]:>6.1%}" if t[k] is not None else f"{'-':>6}"
                         for k in (0, 1, 2, 3))
              + f" {r['model_share']:>6.1%} {r['fallbacks']:>5} {r['latency_ms_mean']:>6.0f}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
