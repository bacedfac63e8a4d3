"""Env throughput: hrtml's PettingZoo ParallelEnv vs Overcooked-AI's OvercookedEnv.

    python bench/env_throughput.py [--steps 10000] [--repeats 3] [--seed 0] [--json out.json]

For each classic layout, the same seeded random joint actions as kitchen_throughput.py
(``interact`` with p=0.3, else uniform over the moves and stay) go to both envs, with a
400-tick horizon and a reset whenever a trial ends:

- Overcooked-AI 1.1.0, in its own venv (bench/.venv-overcooked, see overcooked_env.py):
  ``OvercookedEnv.from_mdp(mdp, horizon=400).step(joint_action)``, alone ("plain") and
  followed by ``env.lossless_state_encoding_mdp(env.state)`` ("encoded": both players'
  feature planes, what its gym wrapper computes every step); its ``reset()`` rebuilds the
  mdp and so reloads the motion planner ``step`` uses from its pickle every trial, so the
  encoded run is also timed with ``reset(regen_mdp=False)`` ("kept"), which does not;
- hrtml, in this process: ``KitchenParallelEnv(layout, horizon=400).step(actions)`` with
  ``obs="lossless"`` (the same planes, for both agents), with ``obs="featurized"`` (the flat
  vector), and the same step without building observations ("no obs": the kitchen step,
  the rewards and the infos, which is what the env does besides observing).

Each is timed with time.perf_counter over the whole run, best of ``--repeats`` after a
warm-up. The benchmark only prints figures: nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import tempfile
from datetime import UTC, datetime
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR))

from kitchen_throughput import best_of, random_joint_actions
from overcooked_env import (
    CLASSIC_LAYOUTS,
    ensure_venv,
    layout_text,
    run_worker,
    venv_versions,
)

WORKER = BENCH_DIR / "_overcooked_worker.py"
HORIZON = 400
TARGET_RATIO = 5.0


def hrtml_runner(name: str, text: str, obs: str | None, joint_actions):
    """A function that plays the actions through a fresh-reset ParallelEnv."""
    from hrtml_plugins.envs.game import ACTION_INDEX
    from hrtml_plugins.envs.parallel import KitchenParallelEnv

    from hrtml_core.kitchen.layout_overcooked import parse_overcooked

    layout = parse_overcooked(text, f"{name}.layout", name)
    env = KitchenParallelEnv(layout=layout, horizon=HORIZON, obs=obs or "lossless")
    chef = {a: layout.seats.index(a) for a in env.possible_agents}
    steps = [{a: ACTION_INDEX[ja[chef[a]]] for a in chef} for ja in joint_actions]
    if obs is not None:
        def run() -> None:
            env.reset(seed=0)
            step = env.step
            for actions in steps:
                if not env.agents:
                    env.reset()
                step(actions)
        return run
    game, joint = env.game, [tuple(ja) for ja in joint_actions]

    def run_without_obs() -> None:
        game.reset()
        for ja in joint:
            if game.over:
                game.reset()
            result, shaped = game.step(ja)
            game.rewards(result.reward, shaped)
            game.info(0, result.reward, shaped, result)
            game.info(1, result.reward, shaped, result)
    return run_without_obs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000, help="joint actions per layout")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per side and layout")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--layouts", nargs="+", default=list(CLASSIC_LAYOUTS))
    parser.add_argument("--json", type=Path, help="also write all figures to this JSON file")
    ns = parser.parse_args(argv)
    ensure_venv()
    texts = {n: layout_text(n) for n in ns.layouts}
    actions = {n: random_joint_actions(n, ns.steps, ns.seed) for n in ns.layouts}
    with tempfile.TemporaryDirectory(prefix="hrtml-bench-") as tmp:
        job = Path(tmp) / "env.json"
        job.write_text(json.dumps({
            "layouts": [{"name": n, "layout_file": texts[n], "actions": actions[n]}
                        for n in ns.layouts],
            "repeats": ns.repeats, "horizon": HORIZON}))
        print(f"Overcooked-AI OvercookedEnv: {ns.steps:,} steps x {ns.repeats} repeats per "
              "layout, plain and encoded ...", file=sys.stderr, flush=True)
        oc = run_worker(WORKER, ["env", str(job)], verbose=True)["layouts"]
    rows = []
    for name in ns.layouts:
        n = ns.steps
        row = {"layout": name, "steps": n,
               "overcooked_plain": n / oc[name]["plain"]["best_s"],
               "overcooked_encoded": n / oc[name]["encoded"]["best_s"],
               "overcooked_encoded_kept": n / oc[name]["encoded_kept_planner"]["best_s"]}
        for label, obs in (("hrtml_lossless", "lossless"), ("hrtml_featurized", "featurized"),
                           ("hrtml_no_obs", None)):
            run = hrtml_runner(name, texts[name], obs, actions[name][:500])
            run()  # warm-up
            run = hrtml_runner(name, texts[name], obs, actions[name])
            times = best_of(run, ns.repeats)
            row[label] = n / min(times)
            row[label + "_median"] = n / statistics.median(times)
        row["ratio_encoded"] = row["hrtml_lossless"] / row["overcooked_encoded"]
        row["ratio_encoded_kept"] = row["hrtml_lossless"] / row["overcooked_encoded_kept"]
        row["ratio_plain"] = row["hrtml_no_obs"] / row["overcooked_plain"]
        rows.append(row)
        print(f"{name}: done", file=sys.stderr, flush=True)

    versions = venv_versions()
    print(f"Env throughput (steps/s), {ns.steps:,} seeded random joint actions per layout "
          f"(seed {ns.seed}), horizon {HORIZON} with resets; best of {ns.repeats} runs")
    print(f"hrtml: Python {platform.python_version()}; Overcooked-AI "
          f"{versions.get('overcooked-ai')} (numpy {versions.get('numpy')}) in "
          f"bench/.venv-overcooked; {datetime.now(UTC):%Y-%m-%d}, {platform.machine()}")
    print()
    head = (f"{'layout':<22} {'OC plain':>9} {'OC encoded':>11} {'OC enc kept':>12} "
            f"{'hrtml no obs':>13} {'hrtml lossless':>15} {'hrtml flat':>11} {'ratio enc':>10}"
            f" {'ratio kept':>11} {'ratio plain':>12}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['layout']:<22} {r['overcooked_plain']:>9,.0f} {r['overcooked_encoded']:>11,.0f}"
              f" {r['overcooked_encoded_kept']:>12,.0f}"
              f" {r['hrtml_no_obs']:>13,.0f} {r['hrtml_lossless']:>15,.0f}"
              f" {r['hrtml_featurized']:>11,.0f} {r['ratio_encoded']:>9.1f}x"
              f" {r['ratio_encoded_kept']:>10.1f}x {r['ratio_plain']:>11.1f}x")
    print("-" * len(head))
    worst = min(rows, key=lambda r: r["ratio_encoded"])
    kept = min(rows, key=lambda r: r["ratio_encoded_kept"])
    print(f"minimum ratio with the lossless encoding on: {worst['ratio_encoded']:.1f}x "
          f"({worst['layout']}) against OvercookedEnv as it is, {kept['ratio_encoded_kept']:.1f}x "
          f"({kept['layout']}) against it with reset(regen_mdp=False); target "
          f"{TARGET_RATIO:.0f}x")
    if ns.json:
        ns.json.write_text(json.dumps({
            "date": datetime.now(UTC).isoformat(timespec="seconds"), "steps": ns.steps,
            "repeats": ns.repeats, "seed": ns.seed, "horizon": HORIZON,
            "overcooked_versions": versions, "overcooked": oc, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
