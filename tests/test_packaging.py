"""The built wheel holds every module and data file of the three import roots.

Packages are found from the folders (setup.py) and data is declared once
(pyproject.toml); this builds the wheel and compares it with what is on disk, so a new
subpackage or data folder that would be left out of an install fails here.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROOTS = {"hrtml_core": "hrtml_core", "hrtml_plugins": "plugins", "hrtml_prompts": "prompts"}
DATA = {".toml", ".txt", ".md", ".html", ".css", ".js", ".layout", ".json"}


def shipped_on_disk() -> set[str]:
    """Every file an install must have, by its path inside the wheel."""
    wanted = set()
    for name, folder in ROOTS.items():
        for path in (ROOT / folder).rglob("*"):
            if not path.is_file() or "__pycache__" in path.parts:
                continue
            if path.suffix == ".py" or path.suffix in DATA:
                wanted.add(f"{name}/{path.relative_to(ROOT / folder).as_posix()}")
    return wanted


def test_the_wheel_contains_every_package_and_data_file(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True, check=False,
        timeout=300)
    assert proc.returncode == 0, proc.stderr
    [wheel] = tmp_path.glob("hrtml-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted(shipped_on_disk() - names)
    assert not missing, f"left out of the wheel: {missing[:10]}"
    assert "hrtml_core/web/static/index.html" in names  # data in a folder without __init__
    assert "hrtml_prompts/default/set.toml" in names
    assert not any("__pycache__" in n or n.startswith("tests/") for n in names)
