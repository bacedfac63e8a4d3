"""Team score on cramped_room with Overcooked-AI settings: the robot with a greedy partner.

400 ticks, 20 points a soup, the `inactive` mode (no language), the rules backend,
seeds 0..9. Target: a mean of at least 220. For scale (quoted, not measured here):
Overcooked-AI's own pair of greedy agents scores about 193 there, and ProAgent
reported 197.3 with GPT-3.5.

    python bench/team_score.py [--seeds 10] [--layout cramped_room] [--human greedy]
"""

from __future__ import annotations

import argparse
import statistics
import time

from hrtml_plugins.humans import build_human

from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen import load_layout
from hrtml_core.plugins import get_plugin_manager


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--layout", default="cramped_room")
    ap.add_argument("--human", default="greedy")
    ap.add_argument("--mode", default="inactive")
    ap.add_argument("--planner", default="greedy-dfs")
    args = ap.parse_args()
    layout = load_layout(args.layout)
    pm = get_plugin_manager()
    scores, soups = [], []
    start = time.perf_counter()
    pm = get_plugin_manager()
    for seed in range(args.seeds):
        session = Session(SessionConfig(layout=args.layout, mode=args.mode, seed=seed,
                                        human=args.human, planner=args.planner),
                          build_human(args.human, layout, seed, pm=pm), pm=pm)
        summary = session.run()
        scores.append(summary.score)
        soups.append(summary.soups)
    took = time.perf_counter() - start
    print(f"{args.layout}, robot + {args.human}, mode {args.mode}, planner {args.planner}, "
          f"{layout.trial.ticks} ticks, seeds 0..{args.seeds - 1}")
    print(f"scores {scores}")
    print(f"mean {statistics.mean(scores):.1f}  sd {statistics.pstdev(scores):.1f}  "
          f"soups {statistics.mean(soups):.1f}  ({took:.2f} s; target mean >= 220; "
          f"Overcooked-AI greedy pair ~193, quoted)")


if __name__ == "__main__":
    main()
