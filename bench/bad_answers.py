"""A hosted model that answers nothing usable, side by side with one that fails and rules.

Plays `hrtml eval` (easy, passive, 60-s trials on the virtual clock) against a local
OpenAI-compatible stub server (tests/openai_stub_server.py, loopback only) that answers
every request with `{}`, one that answers HTTP 500, one that answers `{}` after a delay
(so the last answers come after the trial's end), and the rules backend. Prints per
setting the mean score, the fallbacks per trial, the requests the server received and
the attempts the store holds: with every call recorded the last two are equal.

    .venv/bin/python bench/bad_answers.py [--participants 2] [--seconds 60] [--delay 2]

It runs the hrtml its interpreter has installed (run it with another checkout's venv
for that checkout's figures: the baseline side by side).

A measurement, not a test: the figures go to bench/README.md with the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from openai_stub_server import Reply, StubServer  # the tests' stub server

HRTML = [sys.executable, "-m", "hrtml_core.cli"]


def run(llm: str, db: Path, args: argparse.Namespace, env: dict[str, str]) -> dict:
    out = subprocess.run([*HRTML, "eval", "--layouts", "easy", "--modes", "passive",
                          "--participants", str(args.participants), "--seconds",
                          str(args.seconds), "--workers", "1", "--llm", llm, "--db", str(db),
                          "--json", "--quiet"], capture_output=True, text=True, env=env,
                         timeout=1800, check=True, cwd=db.parent)  # the installed hrtml
    [row] = json.loads(out.stdout)
    with sqlite3.connect(db) as conn:
        attempts, late = conn.execute(
            "SELECT coalesce(sum(attempts), 0), coalesce(sum(outcome = 'late'), 0) "
            "FROM backend_calls").fetchone()
    return {"score": row["score_mean"], "fallbacks": row["fallbacks_mean"],
            "attempts_stored": attempts, "late": late}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--participants", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--delay", type=float, default=2.0,
                    help="seconds the slow server waits before each `{}`")
    args = ap.parse_args(argv)
    env = {k: v for k, v in os.environ.items() if k not in ("OPENAI_API_KEY", "HRTML_LLM")}
    settings = [("server answers {}", Reply.chat("{}")),
                ("server answers HTTP 500", Reply.error(500, "down")),
                (f"server answers {{}} after {args.delay:g} s", Reply.chat("{}", delay=args.delay)),
                ("rules (no server)", None)]
    print(f"{'setting':<30}{'score':>8}{'fallbacks':>11}{'requests':>10}{'stored':>8}"
          f"{'late':>6}{'wall s':>8}")
    with tempfile.TemporaryDirectory() as folder:
        for i, (label, reply) in enumerate(settings):
            db = Path(folder) / f"{i}.db"
            start = time.perf_counter()
            if reply is None:
                figures, sent = run("rules", db, args, env), 0
            else:
                with StubServer(default=reply) as server:
                    figures = run("openai/stub-model", db, args,
                                  {**env, "HRTML_LLM_BASE_URL": server.url})
                    sent = len(server.requests)
            print(f"{label:<30}{figures['score']:>8.1f}{figures['fallbacks']:>11.1f}"
                  f"{sent:>10}{figures['attempts_stored']:>8}{figures['late']:>6}"
                  f"{time.perf_counter() - start:>8.1f}")
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
