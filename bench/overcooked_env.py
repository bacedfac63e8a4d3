"""A separate virtual environment with Overcooked-AI 1.1.0, for side-by-side benchmarks.

The project's own code runs in the main interpreter. Overcooked-AI (``overcooked_ai_py``) is
only ever imported inside ``bench/.venv-overcooked``, by a worker script that this module runs
as a subprocess and that answers with one JSON document on its stdout.

    from bench.overcooked_env import ensure_venv, run_worker
    ensure_venv()                      # creates the venv once; later calls are cheap
    result = run_worker("bench/_overcooked_worker.py", ["throughput", "job.json"])

Run ``python bench/overcooked_env.py`` to create (or check) the venv by hand; pass ``--force``
to rebuild it from scratch.

How the venv is filled: first a plain ``pip install overcooked-ai==1.1.0 "numpy<2" scipy``
(1.1.0 declares numpy, tqdm, gym, ipython, pygame and ipywidgets, all of which have wheels or
pure-Python sdists for 3.11). If that fails, the fallback installs ``overcooked-ai==1.1.0``
with ``--no-deps`` plus only what ``overcooked_mdp`` and ``planners`` import at run time:
numpy, scipy (``planning/search.py``), tqdm, and gym (the package's ``__init__`` registers a
gym environment). Either way the venv is checked by importing both modules before it is
marked ready.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import venv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
VENV_DIR = BENCH_DIR / ".venv-overcooked"
# Outside the work tree (nothing to ignore in git), one per venv location.
LOCK_FILE = Path(tempfile.gettempdir()) / (
    "hrtml-venv-overcooked-" + hashlib.sha1(str(VENV_DIR).encode()).hexdigest()[:12] + ".lock"
)
MARKER = VENV_DIR / ".hrtml-bench-ready.json"

OVERCOOKED_SPEC = "overcooked-ai==1.1.0"
FULL_REQUIREMENTS = [OVERCOOKED_SPEC, "numpy<2", "scipy"]
# What overcooked_ai_py's __init__, mdp/overcooked_mdp.py, mdp/actions.py, utils.py,
# planning/planners.py and planning/search.py import (besides the standard library).
NO_DEPS_RUNTIME = ["numpy<2", "scipy", "tqdm", "gym"]
IMPORT_CHECK = (
    "import json, numpy, scipy, overcooked_ai_py.mdp.overcooked_mdp as m, "
    "overcooked_ai_py.planning.planners as p; "
    "from importlib.metadata import version; "
    "print(json.dumps({'overcooked-ai': version('overcooked-ai'), 'numpy': numpy.__version__, "
    "'scipy': scipy.__version__}))"
)


CLASSIC_LAYOUTS = (
    "cramped_room",
    "asymmetric_advantages",
    "coordination_ring",
    "forced_coordination",
    "counter_circuit",
)


def golden_dir() -> Path:
    """The folder of Overcooked-AI golden trajectories (they hold each layout's file text).

    ``$HRTML_GOLDEN_DIR`` if set; else ``shared/golden/overcooked-ai`` beside the work tree.
    """
    env = os.environ.get("HRTML_GOLDEN_DIR")
    candidates = [Path(env)] if env else []
    candidates += [
        BENCH_DIR.parent.parent / "shared" / "golden" / "overcooked-ai",
        Path("/work/shared/golden/overcooked-ai"),
    ]
    for cand in candidates:
        if cand.is_dir():
            return cand
    raise FileNotFoundError(
        "no golden Overcooked-AI folder; set HRTML_GOLDEN_DIR (tried: "
        + ", ".join(map(str, candidates)) + ")"
    )


def layout_text(name: str) -> str:
    """The Overcooked-AI layout file of ``name``, verbatim, as the project's golden copy has it.

    Both sides of every benchmark load their layout from this same text, so that (say)
    counter_circuit has the same tomatoes and orders on both sides whatever the layout files
    in the installed overcooked-ai package say.
    """
    folder = golden_dir()
    files = sorted(folder.glob(f"{name}-seed*.json"))
    if not files:
        raise FileNotFoundError(f"no golden trajectory for layout {name!r} in {folder}")
    return json.loads(files[0].read_text())["layout_file"]


class OvercookedEnvError(RuntimeError):
    """The Overcooked-AI venv could not be built, or a worker in it failed."""


def venv_python() -> Path:
    """The interpreter of the Overcooked-AI venv (it may not exist yet)."""
    if os.name == "nt":  # pragma: no cover - the project runs on Linux
        return VENV_DIR / "Scripts" / "python.exe"
    return VENV_DIR / "bin" / "python"


def _log(msg: str, verbose: bool) -> None:
    if verbose:
        print(f"[overcooked-env] {msg}", file=sys.stderr, flush=True)


@contextlib.contextmanager
def _locked():
    """Serialise venv creation between concurrent benchmark processes."""
    LOCK_FILE.parent.mkdir(parents=True, exist_ok=True)
    with open(LOCK_FILE, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _pip(args: Sequence[str], verbose: bool) -> bool:
    cmd = [str(venv_python()), "-m", "pip", "install", "--disable-pip-version-check", *args]
    _log("$ " + " ".join(cmd), verbose)
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        _log(f"pip failed (exit {proc.returncode}):\n{tail}", verbose)
        return False
    return True


def _check_imports() -> dict[str, str] | None:
    if not venv_python().exists():
        return None
    proc = subprocess.run(
        [str(venv_python()), "-c", IMPORT_CHECK], capture_output=True, text=True, check=False
    )
    if proc.returncode != 0:
        return None
    try:
        return json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


def _read_marker() -> dict[str, Any] | None:
    try:
        data = json.loads(MARKER.read_text())
    except (OSError, ValueError):
        return None
    if data.get("spec") != FULL_REQUIREMENTS or not venv_python().exists():
        return None
    return data


def ensure_venv(force: bool = False, verbose: bool = True) -> Path:
    """Create the Overcooked-AI venv if needed and return its interpreter's path.

    Idempotent: once the venv is built and checked, a marker file records it and later calls
    only read that marker. Safe to call from several processes at once (a file lock).
    """
    if not force and _read_marker() is not None:
        return venv_python()
    with _locked():
        if not force and _read_marker() is not None:  # another process just built it
            return venv_python()
        if force and VENV_DIR.exists():
            _log(f"removing {VENV_DIR}", verbose)
            shutil.rmtree(VENV_DIR)
        if not venv_python().exists():
            _log(f"creating venv at {VENV_DIR} (from {sys.executable})", verbose)
            venv.EnvBuilder(with_pip=True, clear=True).create(VENV_DIR)
        versions = _check_imports()
        method = "already present"
        if versions is None:
            if _pip(FULL_REQUIREMENTS, verbose):
                method = "pip install (with dependencies)"
            else:
                _log("falling back to --no-deps plus the runtime imports", verbose)
                if not (_pip(NO_DEPS_RUNTIME, verbose) and _pip(["--no-deps", OVERCOOKED_SPEC], verbose)):
                    raise OvercookedEnvError(f"could not install {OVERCOOKED_SPEC} into {VENV_DIR}")
                method = "pip install --no-deps + " + ", ".join(NO_DEPS_RUNTIME)
            versions = _check_imports()
            if versions is None:
                proc = subprocess.run(
                    [str(venv_python()), "-c", IMPORT_CHECK],
                    capture_output=True, text=True, check=False,
                )
                raise OvercookedEnvError(
                    f"overcooked_ai_py does not import in {VENV_DIR}:\n{proc.stderr[-3000:]}"
                )
        MARKER.write_text(
            json.dumps({"spec": FULL_REQUIREMENTS, "method": method, "versions": versions}, indent=2)
        )
        _log(f"ready ({method}): {versions}", verbose)
        return venv_python()


def venv_versions() -> dict[str, str]:
    """Package versions inside the venv (from the marker written by ensure_venv)."""
    data = _read_marker() or {}
    return dict(data.get("versions", {}))


def run_worker(
    script: str | os.PathLike[str],
    args: Sequence[str] = (),
    *,
    stdin_json: Any = None,
    timeout: float | None = None,
    ensure: bool = True,
    verbose: bool = False,
) -> Any:
    """Run ``script`` with the venv's interpreter and return the JSON it prints on stdout.

    The worker must print exactly one JSON document on stdout (anything else goes to stderr,
    which is shown only if the worker fails, or its ``[overcooked-worker]`` lines if
    ``verbose``). ``stdin_json``, if given, is sent to the worker as JSON on stdin.
    """
    python = ensure_venv() if ensure else venv_python()
    script = Path(script).resolve()
    env = dict(os.environ)
    # Keep the main environment's site-packages and the project out of the worker.
    env.pop("PYTHONPATH", None)
    env.pop("PYTHONHOME", None)
    env["PYTHONHASHSEED"] = env.get("PYTHONHASHSEED", "0")
    proc = subprocess.run(
        [str(python), str(script), *map(str, args)],
        input=None if stdin_json is None else json.dumps(stdin_json),
        capture_output=True,
        text=True,
        check=False,
        timeout=timeout,
        env=env,
        cwd=str(BENCH_DIR),
    )
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr)
        raise OvercookedEnvError(f"worker {script} {list(args)} exited with {proc.returncode}")
    if verbose:
        # Pass on the worker's own progress lines, not gym's import-time banner.
        for line in proc.stderr.splitlines():
            if line.startswith("[overcooked-worker]"):
                print(line, file=sys.stderr)
    try:
        return json.loads(proc.stdout)
    except ValueError as exc:
        raise OvercookedEnvError(
            f"worker {script} printed no JSON on stdout: {proc.stdout[-2000:]!r}"
        ) from exc


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="rebuild the venv from scratch")
    ns = parser.parse_args(argv)
    python = ensure_venv(force=ns.force)
    print(python)
    print(json.dumps(json.loads(MARKER.read_text()), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
