"""Worker that runs INSIDE bench/.venv-overcooked (Overcooked-AI 1.1.0), never in the main process.

Started by bench/overcooked_env.run_worker as ``python _overcooked_worker.py COMMAND JOB.json``.
It reads the job from the JSON file, prints progress on stderr and exactly one JSON document on
stdout. Commands:

- ``throughput``: time ``OvercookedGridworld.get_state_transition`` over given joint actions
  (several repeats), then replay once more untimed and record ``state.to_dict()`` every
  ``checkpoint_every`` steps and at the end.
- ``trace``: replay the actions and return ``state.to_dict()`` after every step in a window
  (used to find the first step where two kitchens diverge).
- ``record``: replay the actions and return, after every step, ``state.to_dict()`` and the
  sparse and shaped rewards by agent, and every ``encode_every`` steps both players'
  ``lossless_state_encoding`` (its nonzero cells as ``[x, y, layer, value]``), for the
  env tests' golden data (bench/record_env_golden.py).
- ``env``: time ``OvercookedEnv.step`` (``OvercookedEnv.from_mdp(mdp, horizon=...)``, reset
  whenever it is done) over given joint actions, with and without
  ``env.lossless_state_encoding_mdp(env.state)`` after each step (bench/env_throughput.py).
- ``planner``: time ``MotionPlanner(mdp, counter_goals=[])`` construction (no pickle cache:
  the constructor itself never touches disk; only ``from_pickle_or_compute`` does), then the
  latency of ``get_plan(start, goal)`` and of ``min_cost_to_feature(start, [tile])`` over
  random valid (start, goal) pairs drawn from the planner's plan table; returns the pairs so
  the caller can ask hrtml the very same queries.

Layouts are built from the layout-file TEXT in the job (the same text the project loads),
mirroring ``OvercookedGridworld.from_layout_name`` but with ``ast.literal_eval`` instead of
``eval`` and ``from_grid`` on the cleaned grid rows.
"""

from __future__ import annotations

import ast
import contextlib
import gc
import json
import random
import statistics
import sys
import time
import warnings

warnings.filterwarnings("ignore")

# Anything Overcooked-AI (or gym) prints on import must not pollute stdout.
with contextlib.redirect_stdout(sys.stderr):
    from overcooked_ai_py.mdp.actions import Action, Direction
    from overcooked_ai_py.mdp.overcooked_env import OvercookedEnv
    from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld, OvercookedState
    from overcooked_ai_py.planning.planners import MotionPlanner

QUERY_ROUNDS = 3

ACTIONS = {
    "up": Direction.NORTH,  # (0, -1)
    "down": Direction.SOUTH,  # (0, 1)
    "right": Direction.EAST,  # (1, 0)
    "left": Direction.WEST,  # (-1, 0)
    "stay": Action.STAY,  # (0, 0)
    "interact": Action.INTERACT,  # 'interact'
}


def log(msg: str) -> None:
    print(f"[overcooked-worker] {msg}", file=sys.stderr, flush=True)


def mdp_from_layout_text(name: str, layout_text: str) -> OvercookedGridworld:
    """``OvercookedGridworld.from_layout_name`` for a layout file given as text."""
    base_layout_params = ast.literal_eval(layout_text)
    grid = base_layout_params.pop("grid")
    base_layout_params["layout_name"] = name
    # from_layout_name reads start_state before from_grid configures Recipe, so in a fresh
    # process it raises "Recipe class must be configured": set it once the mdp is built.
    start_state = base_layout_params.pop("start_state", None)
    grid = [layout_row.strip() for layout_row in grid.split("\n")]
    mdp = OvercookedGridworld.from_grid(grid, base_layout_params, {})
    if start_state is not None:
        mdp.start_state = OvercookedState.from_dict(start_state)
    return mdp


def jsonable(obj):
    """Tuples to lists, recursively (what a JSON round trip would do)."""
    return json.loads(json.dumps(obj))


def to_oc_actions(joint_actions):
    return [tuple(ACTIONS[a] for a in ja) for ja in joint_actions]


def run_steps(mdp, joint_actions):
    state = mdp.get_standard_start_state()
    transition = mdp.get_state_transition
    for ja in joint_actions:
        state, _ = transition(state, ja)
    return state


def cmd_throughput(job):
    out = {"layouts": {}}
    repeats = int(job.get("repeats", 3))
    every = int(job.get("checkpoint_every", 1000))
    for lay in job["layouts"]:
        name = lay["name"]
        mdp = mdp_from_layout_text(name, lay["layout_file"])
        actions = to_oc_actions(lay["actions"])
        n = len(actions)
        run_steps(mdp, actions[: min(n, 500)])  # warm-up
        times = []
        for r in range(repeats):
            gc.collect()
            t0 = time.perf_counter()
            run_steps(mdp, actions)
            times.append(time.perf_counter() - t0)
            log(f"{name}: repeat {r + 1}/{repeats}: {n / times[-1]:,.0f} steps/s")
        # Untimed replay for the sanity check.
        state = mdp.get_standard_start_state()
        checkpoints = {}
        total_sparse = 0
        for i, ja in enumerate(actions, start=1):
            state, infos = mdp.get_state_transition(state, ja)
            total_sparse += sum(infos["sparse_reward_by_agent"])
            if i % every == 0 or i == n:
                checkpoints[str(i)] = jsonable(state.to_dict())
        out["layouts"][name] = {
            "steps": n,
            "times_s": times,
            "best_s": min(times),
            "median_s": statistics.median(times),
            "checkpoints": checkpoints,
            "total_sparse_reward": total_sparse,
            "start_state": jsonable(mdp.get_standard_start_state().to_dict()),
        }
    return out


def cmd_trace(job):
    mdp = mdp_from_layout_text(job["name"], job["layout_file"])
    actions = to_oc_actions(job["actions"])
    lo, hi = int(job["from_step"]), int(job["to_step"])
    state = mdp.get_standard_start_state()
    states = {}
    for i, ja in enumerate(actions[:hi], start=1):
        state, _ = mdp.get_state_transition(state, ja)
        if i >= lo:
            states[str(i)] = jsonable(state.to_dict())
    return {"states": states}


def nonzero_cells(encoding):
    """A (width, height, layers) array as its nonzero cells, [x, y, layer, value]."""
    return [[int(x), int(y), int(c), int(encoding[x, y, c])]
            for x, y, c in zip(*encoding.nonzero())]


def cmd_record(job):
    out = {"layouts": {}}
    for lay in job["layouts"]:
        mdp = mdp_from_layout_text(lay["name"], lay["layout_file"])
        horizon = int(lay.get("horizon", 400))
        every = int(lay.get("encode_every", 20))
        state = mdp.get_standard_start_state()
        encodings = {"0": [nonzero_cells(e) for e in mdp.lossless_state_encoding(state, horizon)]}
        steps = []
        for t, ja in enumerate(to_oc_actions(lay["actions"]), start=1):
            state, infos = mdp.get_state_transition(state, ja)
            steps.append({"state": jsonable(state.to_dict()),
                          "sparse_by_agent": list(infos["sparse_reward_by_agent"]),
                          "shaped_by_agent": list(infos["shaped_reward_by_agent"])})
            if t % every == 0:
                encodings[str(t)] = [nonzero_cells(e)
                                     for e in mdp.lossless_state_encoding(state, horizon)]
        out["layouts"][lay["name"]] = {
            "start_state": jsonable(mdp.get_standard_start_state().to_dict()),
            "shape": [int(v) for v in mdp.get_lossless_state_encoding_shape()],
            "steps": steps, "encodings": encodings}
    return out


def run_env(env, actions, encode, regen=True):
    env.reset(regen_mdp=regen)
    step, encode_fn = env.step, env.lossless_state_encoding_mdp
    for ja in actions:
        if env.is_done():
            env.reset(regen_mdp=regen)
        step(ja)
        if encode:
            encode_fn(env.state)


def cmd_env(job):
    """Three ways: plain steps, steps + encoding, and steps + encoding with
    ``reset(regen_mdp=False)``, which keeps the motion planner that ``step`` needs instead of
    loading it again from its pickle after every reset (the default, and the gym wrapper's)."""
    out = {"layouts": {}}
    repeats = int(job.get("repeats", 3))
    for lay in job["layouts"]:
        name = lay["name"]
        mdp = mdp_from_layout_text(name, lay["layout_file"])
        env = OvercookedEnv.from_mdp(mdp, horizon=int(job.get("horizon", 400)), info_level=0)
        actions = to_oc_actions(lay["actions"])
        figures = {}
        for label, encode, regen in (("plain", False, True), ("encoded", True, True),
                                     ("encoded_kept_planner", True, False)):
            run_env(env, actions[:500], encode, regen)  # warm-up (and the planner pickle)
            times = []
            for _ in range(repeats):
                gc.collect()
                t0 = time.perf_counter()
                run_env(env, actions, encode, regen)
                times.append(time.perf_counter() - t0)
            log(f"{name}: {label}: {len(actions) / min(times):,.0f} steps/s")
            figures[label] = {
                "times_s": times, "best_s": min(times), "median_s": statistics.median(times)}
        out["layouts"][name] = {"steps": len(actions), **figures}
    return out


def percentile(sorted_values, q):
    if not sorted_values:
        return float("nan")
    k = (len(sorted_values) - 1) * q
    f = int(k)
    c = min(f + 1, len(sorted_values) - 1)
    return sorted_values[f] + (sorted_values[c] - sorted_values[f]) * (k - f)


def cmd_planner(job):
    out = {"layouts": {}}
    repeats = int(job.get("repeats", 3))
    n_queries = int(job.get("n_queries", 20000))
    seed = job.get("seed", 0)
    n_check = int(job.get("n_check", 2000))
    timer = time.perf_counter_ns
    # Cost of the timer itself, so that query latencies can be read against it.
    samples = []
    for _ in range(20000):
        t0 = timer()
        samples.append(timer() - t0)
    samples.sort()
    out["timer_overhead_ns_p50"] = percentile(samples, 0.5)
    for lay in job["layouts"]:
        name = lay["name"]
        mdp = mdp_from_layout_text(name, lay["layout_file"])
        MotionPlanner(mdp, counter_goals=[])  # warm-up (first use of scipy's csgraph, caches)
        builds = []
        mp = None
        for r in range(repeats):
            mp = None
            gc.collect()
            t0 = time.perf_counter()
            mp = MotionPlanner(mdp, counter_goals=[])
            builds.append(time.perf_counter() - t0)
            log(f"{name}: MotionPlanner build {r + 1}/{repeats}: {builds[-1] * 1e3:.1f} ms")
        valid_starts = mdp.get_valid_player_positions_and_orientations()
        valid_goals = [g for g in valid_starts if mp.is_valid_motion_goal(g)]
        keys = list(mp.all_plans.keys())
        rng = random.Random(f"{seed}:{name}")
        pairs = [keys[rng.randrange(len(keys))] for _ in range(n_queries)]
        # The tile each goal faces: the question "cost from this start to interact with that
        # tile" is what hrtml's cost table answers; MotionPlanner.min_cost_to_feature is its
        # Overcooked-AI counterpart (the min over the tile's goal states, +1 for interact).
        features = [(s, Action.move_in_direction(g[0], g[1])) for s, g in pairs]
        get_plan = mp.get_plan
        min_cost = mp.min_cost_to_feature
        figures = {}
        for label, fn, args in (
            ("get_plan", get_plan, pairs),
            ("min_cost_to_feature", lambda s, f, mc=min_cost: mc(s, [f]), features),
        ):
            for a, b in args[:1000]:  # warm-up
                fn(a, b)
            rounds = []
            for _ in range(QUERY_ROUNDS):  # keep the round with the lowest median
                lat = []
                for a, b in args:
                    t0 = timer()
                    fn(a, b)
                    lat.append(timer() - t0)
                lat.sort()
                rounds.append(lat)
            lat = min(rounds, key=lambda r: percentile(r, 0.5))
            t0 = time.perf_counter()
            for a, b in args:
                fn(a, b)
            batch = time.perf_counter() - t0
            figures[label] = {
                "p50_ns": percentile(lat, 0.5),
                "p99_ns": percentile(lat, 0.99),
                "mean_batch_ns": batch / len(args) * 1e9,
            }
        out["layouts"][name] = {
            "build_times_s": builds,
            "build_best_s": min(builds),
            "build_median_s": statistics.median(builds),
            "n_start_states": len(valid_starts),
            "n_goal_states": len(valid_goals),
            "n_plans": len(keys),
            "n_queries": n_queries,
            "queries": figures,
            # Every queried pair as [start x, y, dx, dy, goal x, y, dx, dy], so the caller can
            # time hrtml on the very same queries, and the costs of the first n_check ones.
            "pairs": [[*s[0], *s[1], *g[0], *g[1]] for s, g in pairs],
            "plan_costs": [get_plan(s, g)[2] for s, g in pairs[:n_check]],
            "feature_costs": [min_cost(s, [f]) for s, f in features[:n_check]],
        }
    return out


COMMANDS = {"throughput": cmd_throughput, "trace": cmd_trace, "planner": cmd_planner,
            "record": cmd_record, "env": cmd_env}


def main(argv):
    if len(argv) != 3 or argv[1] not in COMMANDS:
        print(f"usage: {argv[0]} {{{','.join(COMMANDS)}}} JOB.json", file=sys.stderr)
        return 2
    with open(argv[2]) as fh:
        job = json.load(fh)
    with contextlib.redirect_stdout(sys.stderr):
        result = COMMANDS[argv[1]](job)
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
