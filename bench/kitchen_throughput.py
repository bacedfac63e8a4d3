"""Kitchen throughput: hrtml's `Kitchen.step` vs Overcooked-AI's `get_state_transition`.

    python bench/kitchen_throughput.py [--steps 20000] [--repeats 5] [--seed 0] [--json out.json]

For each classic layout, a fixed seed draws random joint actions (``interact`` with p=0.3,
else uniform over up/down/left/right/stay, as in the project's golden trajectories). Both
kitchens start from the layout's start state and take exactly those actions:

- Overcooked-AI 1.1.0, in its own venv (bench/.venv-overcooked, see overcooked_env.py):
  ``state, infos = mdp.get_state_transition(state, joint_action)``, the mdp built from the
  same layout-file text as hrtml's (``from_grid`` on the cleaned rows, like
  ``from_layout_name``);
- hrtml, in this process: the core form ``Kitchen(layout).step(state, joint_action).state``
  and the adapter form ``hrtml_core.compat.overcooked_ai.load_layout(text).step(joint_action)``.

Each side is timed with time.perf_counter over the whole run, ``--repeats`` times after a
short warm-up; the table shows the best repeat (medians are in the --json output). Then both
kitchens replay the actions untimed and their states are compared every 1000 steps and at the
end (hrtml's ``to_overcooked_dict(state)`` vs Overcooked-AI's ``state.to_dict()``, tuples as
lists, objects in position order); a mismatch is narrowed down to the first diverging step.

The benchmark only prints figures: nothing here asserts on a timing.
"""

from __future__ import annotations

import argparse
import gc
import inspect
import json
import platform
import random
import statistics
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR))

from overcooked_env import (
    CLASSIC_LAYOUTS,
    ensure_venv,
    layout_text,
    run_worker,
    venv_versions,
)

WORKER = BENCH_DIR / "_overcooked_worker.py"
MOVES = ("up", "down", "left", "right", "stay")
P_INTERACT = 0.3
CHECK_EVERY = 1000
TARGET_RATIO = 5.0


# ------------------------------------------------------------ actions ----

def random_joint_actions(name: str, steps: int, seed: int) -> list[tuple[str, str]]:
    """Seeded random joint actions for one layout (the seed and the name fix them)."""
    rng = random.Random(f"kitchen-throughput:{seed}:{name}")

    def one() -> str:
        return "interact" if rng.random() < P_INTERACT else rng.choice(MOVES)

    return [(one(), one()) for _ in range(steps)]


# --------------------------------------------------------------- hrtml ----

class HrtmlSide:
    """hrtml's kitchen for one layout, in the core and the adapter form."""

    def __init__(self, name: str, text: str) -> None:
        from hrtml_core.compat import overcooked_ai as compat
        from hrtml_core.kitchen import Kitchen

        self.name = name
        self.text = text
        self._compat = compat
        try:
            self.adapter = compat.load_layout(text, name=name)
        except TypeError:  # an adapter without the name argument
            self.adapter = compat.load_layout(text)
        layout = self._layout_of(self.adapter)
        self.kitchen = Kitchen(layout)
        self._to_dict = self._make_to_dict(layout)

    def _layout_of(self, adapter: Any):
        for attr in ("layout",):
            layout = getattr(adapter, attr, None)
            if layout is not None and not callable(layout):
                return layout
        kitchen = getattr(adapter, "kitchen", None)
        if kitchen is not None and getattr(kitchen, "layout", None) is not None:
            return kitchen.layout
        from hrtml_core.kitchen.layout_overcooked import parse_overcooked

        return parse_overcooked(self.text, f"{self.name}.layout", self.name)

    def _make_to_dict(self, layout: Any) -> Callable[[Any], dict]:
        fn = self._compat.to_overcooked_dict
        params = list(inspect.signature(fn).parameters.values())
        required = [p for p in params if p.default is inspect.Parameter.empty
                    and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        if len(required) >= 2:
            return lambda state: fn(state, layout)
        return fn

    def to_dict(self, state: Any) -> dict:
        return self._to_dict(state)

    def run_core(self, actions: list[tuple[str, str]]) -> Any:
        step = self.kitchen.step
        state = self.kitchen.reset()
        for ja in actions:
            state = step(state, ja).state
        return state

    def run_adapter(self, actions: list[tuple[str, str]]) -> Any:
        adapter = self.adapter
        adapter.reset()
        step = adapter.step
        result = None
        for ja in actions:
            result = step(ja)
        return result

    def checkpoints(self, actions: list[tuple[str, str]], every: int) -> tuple[dict, int, dict]:
        """States every `every` steps and at the end, the total reward, and event counts."""
        state = self.kitchen.reset()
        out: dict[str, dict] = {}
        reward = 0
        events: Counter[str] = Counter()
        n = len(actions)
        for i, ja in enumerate(actions, start=1):
            result = self.kitchen.step(state, ja)
            state = result.state
            reward += result.reward
            events.update(str(e.kind) for e in result.events)
            if i % every == 0 or i == n:
                out[str(i)] = normalise(self.to_dict(state))
        return out, reward, dict(events)

    def states_between(self, actions: list[tuple[str, str]], lo: int, hi: int) -> dict:
        state = self.kitchen.reset()
        out = {}
        for i, ja in enumerate(actions[:hi], start=1):
            state = self.kitchen.step(state, ja).state
            if i >= lo:
                out[str(i)] = normalise(self.to_dict(state))
        return out


def wait_for_hrtml(timeout_s: float = 0.0, poll_s: float = 30.0) -> None:
    """Import the hrtml kitchen API, polling (while it is being written) up to timeout_s."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            from hrtml_core.compat.overcooked_ai import load_layout, to_overcooked_dict  # noqa
            from hrtml_core.kitchen import Kitchen  # noqa: F401

            return
        except ImportError as exc:
            if time.monotonic() >= deadline:
                raise SystemExit(f"hrtml's kitchen API does not import yet: {exc}") from None
            print(f"waiting for hrtml_core.compat.overcooked_ai ({exc})", file=sys.stderr)
            time.sleep(poll_s)
            for mod in [m for m in sys.modules if m.startswith("hrtml_core")]:
                del sys.modules[mod]


# ------------------------------------------------------------- compare ----

def normalise(d: dict) -> dict:
    """A state dict as JSON would carry it, objects in (position, name) order."""
    d = json.loads(json.dumps(d))
    if isinstance(d.get("objects"), list):
        d["objects"] = sorted(d["objects"], key=lambda o: (o.get("position"), o.get("name")))
    return d


def first_difference(a: Any, b: Any, path: str = "") -> str | None:
    """Where two JSON values first differ, as `path: a != b`."""
    if type(a) is not type(b):
        return f"{path or '.'}: {a!r} != {b!r}"
    if isinstance(a, dict):
        for key in list(a) + [k for k in b if k not in a]:
            if key not in a or key not in b:
                return f"{path}.{key}: only in {'hrtml' if key in a else 'overcooked'}"
            diff = first_difference(a[key], b[key], f"{path}.{key}")
            if diff:
                return diff
        return None
    if isinstance(a, list):
        for i, (x, y) in enumerate(zip(a, b)):
            diff = first_difference(x, y, f"{path}[{i}]")
            if diff:
                return diff
        if len(a) != len(b):
            return f"{path}: {len(a)} items != {len(b)} items"
        return None
    return None if a == b else f"{path or '.'}: {a!r} != {b!r}"


def compare(name: str, text: str, actions, hr: HrtmlSide, oc: dict, tmp: Path) -> dict:
    mine, hr_reward, events = hr.checkpoints(actions, CHECK_EVERY)
    theirs = {k: normalise(v) for k, v in oc["checkpoints"].items()}
    report: dict[str, Any] = {"agree": True, "reward_hrtml": hr_reward,
                              "reward_overcooked": oc["total_sparse_reward"], "events": events}
    bad = [int(k) for k in sorted(theirs, key=int) if mine.get(k) != theirs[k]]
    if hr_reward != oc["total_sparse_reward"] and not bad:
        report.update(agree=False, detail=f"rewards differ: {hr_reward} != "
                      f"{oc['total_sparse_reward']}")
    if not bad:
        return report
    k = bad[0]
    lo = max(1, k - CHECK_EVERY + 1)
    job = tmp / f"trace-{name}.json"
    job.write_text(json.dumps({"name": name, "layout_file": text, "actions": actions,
                               "from_step": lo, "to_step": k}))
    oc_states = {s: normalise(v) for s, v in
                 run_worker(WORKER, ["trace", str(job)])["states"].items()}
    hr_states = hr.states_between(actions, lo, k)
    step = next(i for i in range(lo, k + 1) if hr_states[str(i)] != oc_states[str(i)])
    report.update(
        agree=False,
        step=step,
        joint_action=list(actions[step - 1]),
        detail=first_difference(hr_states[str(step)], oc_states[str(step)]),
    )
    return report


# --------------------------------------------------------------- timing ----

def best_of(fn: Callable[[], Any], repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="joint actions per layout")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per side and layout")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--layouts", nargs="+", default=list(CLASSIC_LAYOUTS))
    parser.add_argument("--json", type=Path, help="also write all figures to this JSON file")
    parser.add_argument("--wait", type=float, default=0.0,
                        help="seconds to wait for hrtml's kitchen API to import")
    ns = parser.parse_args(argv)

    wait_for_hrtml(ns.wait)
    ensure_venv()
    texts = {name: layout_text(name) for name in ns.layouts}
    actions = {name: random_joint_actions(name, ns.steps, ns.seed) for name in ns.layouts}

    with tempfile.TemporaryDirectory(prefix="hrtml-bench-") as tmpdir:
        tmp = Path(tmpdir)
        job = tmp / "throughput.json"
        job.write_text(json.dumps({
            "layouts": [{"name": n, "layout_file": texts[n], "actions": actions[n]}
                        for n in ns.layouts],
            "repeats": ns.repeats,
            "checkpoint_every": CHECK_EVERY,
        }))
        print(f"Overcooked-AI: {ns.steps:,} steps x {ns.repeats} repeats per layout ...",
              file=sys.stderr, flush=True)
        oc = run_worker(WORKER, ["throughput", str(job)], verbose=True)["layouts"]

        rows = []
        for name in ns.layouts:
            hr = HrtmlSide(name, texts[name])
            acts = actions[name]
            hr.run_core(acts[:500])  # warm-up
            core = best_of(lambda hr=hr, acts=acts: hr.run_core(acts), ns.repeats)
            adapter = best_of(lambda hr=hr, acts=acts: hr.run_adapter(acts), ns.repeats)
            check = compare(name, texts[name], acts, hr, oc[name], tmp)
            n = len(acts)
            rows.append({
                "layout": name,
                "steps": n,
                "overcooked_steps_per_s": n / oc[name]["best_s"],
                "overcooked_median_steps_per_s": n / oc[name]["median_s"],
                "hrtml_core_steps_per_s": n / min(core),
                "hrtml_core_median_steps_per_s": n / statistics.median(core),
                "hrtml_adapter_steps_per_s": n / min(adapter),
                "hrtml_adapter_median_steps_per_s": n / statistics.median(adapter),
                "check": check,
            })
            r = rows[-1]
            r["ratio_core"] = r["hrtml_core_steps_per_s"] / r["overcooked_steps_per_s"]
            r["ratio_adapter"] = r["hrtml_adapter_steps_per_s"] / r["overcooked_steps_per_s"]

    versions = venv_versions()
    print(f"Kitchen throughput, {ns.steps:,} seeded random joint actions per layout "
          f"(seed {ns.seed}, interact p={P_INTERACT}); best of {ns.repeats} runs")
    print(f"hrtml: Python {platform.python_version()}; Overcooked-AI {versions.get('overcooked-ai')}"
          f" (numpy {versions.get('numpy')}) in bench/.venv-overcooked; "
          f"{datetime.now(UTC):%Y-%m-%d}, {platform.machine()}, "
          f"{_cores()} cores")
    print()
    head = (f"{'layout':<22} {'overcooked/s':>13} {'hrtml core/s':>13} {'ratio':>7} "
            f"{'hrtml adapter/s':>16} {'ratio':>7}  states")
    print(head)
    print("-" * len(head))
    for r in rows:
        c = r["check"]
        verdict = "states agree" if c["agree"] else (
            f"DIVERGE at step {c['step']} {tuple(c['joint_action'])}: {c['detail']}"
            if "step" in c else f"DIVERGE: {c['detail']}")
        print(f"{r['layout']:<22} {r['overcooked_steps_per_s']:>13,.0f} "
              f"{r['hrtml_core_steps_per_s']:>13,.0f} {r['ratio_core']:>6.1f}x "
              f"{r['hrtml_adapter_steps_per_s']:>16,.0f} {r['ratio_adapter']:>6.1f}x  {verdict}")
    print("-" * len(head))
    min_core = min(rows, key=lambda r: r["ratio_core"])
    min_adapter = min(rows, key=lambda r: r["ratio_adapter"])
    print(f"minimum ratio hrtml/overcooked, core Kitchen.step: {min_core['ratio_core']:.1f}x "
          f"({min_core['layout']}); adapter: {min_adapter['ratio_adapter']:.1f}x "
          f"({min_adapter['layout']}); target {TARGET_RATIO:.0f}x")
    rewards = ", ".join(f"{r['layout']} {r['check']['reward_hrtml']}/"
                        f"{r['check']['reward_overcooked']}" for r in rows)
    print(f"delivery reward over the run (hrtml/overcooked): {rewards}")
    kinds = ("added_to_pot", "started_cooking", "plated", "delivered")
    print("what the random actions did (hrtml events): " + "; ".join(
        f"{r['layout']} " + "/".join(str(r["check"]["events"].get(k, 0)) for k in kinds)
        for r in rows) + "  (ingredients potted/soups started/plated/delivered)")
    agree = sum(r["check"]["agree"] for r in rows)
    print(f"final and every-{CHECK_EVERY}-step states: {agree}/{len(rows)} layouts agree")

    if ns.json:
        ns.json.write_text(json.dumps({
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "steps": ns.steps, "repeats": ns.repeats, "seed": ns.seed,
            "overcooked_versions": versions, "rows": rows,
        }, indent=2))
    return 0


def _cores() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


if __name__ == "__main__":
    raise SystemExit(main())
