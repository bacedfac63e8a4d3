"""Record, from Overcooked-AI 1.1.0, the golden data the env tests check hrtml against.

    python bench/record_env_golden.py [--out tests/data]

Runs in bench/.venv-overcooked (see overcooked_env.py), never in this process:

- ``golden/tutorial_1-seed7.json``: a 400-step trajectory on Overcooked-AI's ``tutorial_1``
  (a ``start_state`` with a soup already in a pot), in the format of the other golden
  trajectories, so tests/test_golden_overcooked.py replays it like them; the actions are
  seeded random ones (``interact`` with p=0.3, else uniform), as kitchen_throughput.py draws.
- ``golden_env/<trajectory>.json``: for every golden trajectory, Overcooked-AI's shaped
  reward by agent after every step (``BASE_REW_SHAPING_PARAMS``) and both players'
  ``lossless_state_encoding`` (horizon 400) every 20 steps, as nonzero cells
  ``[x, y, layer, value]``; tests/test_envs_golden.py compares the envs with them.

The layout text of ``tutorial_1`` is tests/data/tutorial_1.layout, a verbatim copy of the
file in the overcooked-ai 1.1.0 package.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import tempfile
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR))

from overcooked_env import ensure_venv, run_worker

WORKER = BENCH_DIR / "_overcooked_worker.py"
TUTORIAL_SEED = 7
STEPS = 400
MOVES = ("up", "down", "left", "right", "stay")


def random_actions(seed: int, steps: int) -> list[list[str]]:
    rng = random.Random(seed)

    def one() -> str:
        return "interact" if rng.random() < 0.3 else rng.choice(MOVES)

    return [[one(), one()] for _ in range(steps)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=BENCH_DIR.parent / "tests" / "data")
    ns = parser.parse_args(argv)
    ensure_venv()
    golden = ns.out / "golden"
    tutorial_text = (ns.out / "tutorial_1.layout").read_text()
    tutorial_actions = random_actions(TUTORIAL_SEED, STEPS)
    records = {p.stem: json.loads(p.read_text()) for p in sorted(golden.glob("*.json"))
               if not p.stem.startswith("tutorial_1")}
    jobs = [{"name": rec["layout"], "key": stem, "layout_file": rec["layout_file"],
             "actions": [s["joint_action"] for s in rec["steps"]]}
            for stem, rec in records.items()]
    jobs.append({"name": "tutorial_1", "key": f"tutorial_1-seed{TUTORIAL_SEED}",
                 "layout_file": tutorial_text, "actions": tutorial_actions})
    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="hrtml-golden-") as tmp:
        for job in jobs:  # one layout per call: several share a layout name
            path = Path(tmp) / "job.json"
            path.write_text(json.dumps({"layouts": [job]}))
            out[job["key"]] = run_worker(WORKER, ["record", str(path)])["layouts"][job["name"]]

    key = f"tutorial_1-seed{TUTORIAL_SEED}"
    rec = out[key]
    steps = [{"t": t, "joint_action": ja, "sparse_reward": sum(s["sparse_by_agent"]),
              "state": s["state"]}
             for t, (ja, s) in enumerate(zip(tutorial_actions, rec["steps"], strict=True))]
    (golden / f"{key}.json").write_text(json.dumps({
        "source": "overcooked-ai==1.1.0 (PyPI), OvercookedGridworld.get_state_transition, "
                  "recorded by bench/record_env_golden.py",
        "layout": "tutorial_1", "layout_file": tutorial_text, "seed": TUTORIAL_SEED,
        "policy": "uniform random over up/down/left/right/stay, interact with p=0.3",
        "start_state": rec["start_state"], "steps": steps,
        "total_sparse_reward": sum(s["sparse_reward"] for s in steps)}))
    env_dir = ns.out / "golden_env"
    env_dir.mkdir(exist_ok=True)
    for stem, rec in out.items():
        (env_dir / f"{stem}.json").write_text(json.dumps({
            "trajectory": stem, "horizon": STEPS, "shape": rec["shape"],
            "shaped_by_agent": [s["shaped_by_agent"] for s in rec["steps"]],
            "encodings": rec["encodings"]}))
        shaped = sum(sum(s["shaped_by_agent"]) for s in rec["steps"])
        print(f"{stem}: shaped reward {shaped}, {len(rec['encodings'])} encodings")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
