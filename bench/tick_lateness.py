"""How late the game loop's ticks start while a slow backend's calls run beside it.

Plays wall-clock trials (0.25 s ticks, as people play) with the `active` mode, so
assignment, suggestion and look-ahead calls go to the backend, and prints the
p50/p99/max lateness of tick starts against the schedule. The target: p99 under a
tenth of a tick. Backends: `local` (the bundled SmolLM2 under llama.cpp; needs
`hrtml[local]`) and, for comparison, `rules`.

    python bench/tick_lateness.py [--seconds 30] [--llm local,rules]
"""

from __future__ import annotations

import argparse
import statistics

from hrtml_plugins.humans import build_human

from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen import load_layout
from hrtml_core.plugins import get_plugin_manager


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else 0.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--llm", default="local,rules")
    ap.add_argument("--layout", default="easy")
    args = ap.parse_args()
    layout = load_layout(args.layout)
    pm = get_plugin_manager()
    tick_ms = layout.trial.tick_seconds * 1000
    print(f"tick lateness on {args.layout}, wall clock, {args.seconds:g} s trials, "
          f"mode active, tick {tick_ms:g} ms (target p99 < {tick_ms / 10:g} ms)")
    print(f"{'backend':<8} {'ticks':>5} {'calls':>5} {'fallbacks':>9} {'p50 ms':>7} "
          f"{'p99 ms':>7} {'max ms':>7} {'score':>5}")
    pm = get_plugin_manager()
    for llm in args.llm.split(","):
        human = build_human("follower", layout, 0, pm=pm)
        session = Session(SessionConfig(layout=args.layout, mode="active", backend=llm,
                                        virtual_clock=False, seconds=args.seconds,
                                        suggest_every=10.0), human, pm=pm)
        summary = session.run()
        late = session.lateness_ms
        print(f"{llm:<8} {len(late):>5} {summary.calls:>5} {summary.fallbacks:>9} "
              f"{statistics.median(late):>7.2f} {percentile(late, 0.99):>7.2f} "
              f"{max(late):>7.2f} {summary.score:>5}")


if __name__ == "__main__":
    main()
