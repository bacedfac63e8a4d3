"""Robot motion-layer figures: latency of `RobotExecutor.act` during play.

    python bench/robot_bench.py [--trials 5] [--seed 0] [--planner astar|greedy-dfs]

For every built-in layout, runs `--trials` full-length trials (the layout's
trial clock) with the robot on its chef and a human that random-walks (any of
the six actions, uniformly). The robot gets random goals: one to three
reachable target positions (interact), or now and then a floor cell to walk
to; a new goal when the previous one is done, unreachable or 40 ticks old.
Each `act` is timed alone with perf_counter_ns; prints p50 / p99 / max (µs)
per layout and over all layouts, and how the robot spent its ticks. The
target is p99 well under 1 ms. Nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hrtml_plugins.planners import AStarPlanner, GreedyDFSPlanner

from hrtml_core.framework.robot import Goal, RobotExecutor
from hrtml_core.kitchen import ACTIONS, Kitchen, builtin_layout_names, load_layout
from hrtml_core.planning import cost_table

PLANNERS = {"astar": AStarPlanner, "greedy-dfs": GreedyDFSPlanner}


def random_goal(rng: random.Random, layout, cell) -> Goal:
    table = cost_table(layout)
    reachable = [p.id for p in layout.positions if table.cell_cost(cell, p.id) is not None]
    if rng.random() < 0.2 or not reachable:
        return Goal(destination=rng.choice(layout.free_cells), label="move")
    k = min(len(reachable), rng.randint(1, 3))
    return Goal(targets=tuple(rng.sample(reachable, k)), label="random")


def run_layout(name: str, trials: int, seed: int, planner_name: str) -> tuple[list[int], Counter]:
    layout = load_layout(name)
    kitchen = Kitchen(layout)
    rng = random.Random(seed)
    robot = layout.robot
    times: list[int] = []
    statuses: Counter = Counter()
    for trial in range(trials):
        ex = RobotExecutor(layout, PLANNERS[planner_name](), robot, seed=seed + trial)
        state = kitchen.reset()
        age = 0
        ex.set_goal(random_goal(rng, layout, state.chefs[robot].cell))
        for _ in range(layout.trial.ticks):
            if ex.status in ("interacting", "arrived", "unreachable") or age >= 40:
                ex.set_goal(random_goal(rng, layout, state.chefs[robot].cell))
                age = 0
            t0 = time.perf_counter_ns()
            action = ex.act(state)
            times.append(time.perf_counter_ns() - t0)
            statuses[ex.status] += 1
            age += 1
            human = rng.choice(ACTIONS)
            joint = layout.seats.joint({"robot": action, "human": human})
            state = kitchen.step(state, joint).state
    return times, statuses


def pct(sorted_values: list[int], q: float) -> float:
    i = min(len(sorted_values) - 1, int(q * len(sorted_values)))
    return sorted_values[i] / 1000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--planner", choices=sorted(PLANNERS), default="astar")
    args = ap.parse_args()
    everything: list[int] = []
    print(f"RobotExecutor.act latency (µs), planner={args.planner}, "
          f"{args.trials} trials per layout, random-walking human")
    print(f"{'layout':24} {'ticks':>6} {'p50':>7} {'p99':>7} {'max':>8}  statuses")
    for name in builtin_layout_names():
        times, statuses = run_layout(name, args.trials, args.seed, args.planner)
        everything += times
        times.sort()
        share = ", ".join(f"{k} {v / len(times):.0%}" for k, v in statuses.most_common())
        print(f"{name:24} {len(times):6d} {pct(times, .5):7.1f} {pct(times, .99):7.1f} "
              f"{times[-1] / 1000:8.1f}  {share}")
    everything.sort()
    print(f"{'all':24} {len(everything):6d} {pct(everything, .5):7.1f} "
          f"{pct(everything, .99):7.1f} {everything[-1] / 1000:8.1f}")


if __name__ == "__main__":
    main()
