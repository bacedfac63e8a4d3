"""The README's quickstart stays true: CI runs its test command, verbatim."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

from typer.testing import CliRunner

from hrtml_core.cli import make_app

ROOT = Path(__file__).resolve().parents[1]


def quickstart_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quickstart", 1)[1].split("\n## ", 1)[0]
    return [block.strip() for block in re.findall(r"```bash\n(.*?)```", section, re.DOTALL)]


def test_quickstart_is_two_commands():
    commands = quickstart_commands()
    assert len(commands) == 2
    assert all("\n" not in c for c in commands)
    assert "hrtml eval" in commands[0] and "pytest" in commands[1]


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert quickstart_commands()[1] in ci


def usage_lines() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Usage", 1)[1].split("\n## ", 1)[0]
    block = re.findall(r"```bash\n(.*?)```", section, re.DOTALL)[0]
    return [line.split("  #")[0].strip() for line in block.splitlines() if line.strip()]


def test_the_readme_example_layout_exists_and_its_usage_line_runs(monkeypatch):
    """`hrtml layouts show examples/my.layout --json`, run as the README writes it."""
    [line] = [u for u in usage_lines() if u.startswith("hrtml layouts show examples/")]
    args = shlex.split(line)[1:]
    assert (ROOT / args[2]).is_file()
    monkeypatch.chdir(ROOT)  # the README's commands run from a clone's root
    result = CliRunner().invoke(make_app(), args)
    assert result.exit_code == 0, result.output
    shown = json.loads(result.output)
    assert shown["name"] == "my" and shown["width"] == 7


EXTRAS = {"hrtml report": "[report]", "hrtml play": "[web]", "hrtml study": "[web]",
          "hrtml replay": "[web]", "--llm local": "[local]"}


def test_usage_lines_say_which_extra_a_command_needs():
    text = (ROOT / "README.md").read_text()
    block = text.split("## Usage", 1)[1].split("```", 2)[1]
    lines = [line for line in block.splitlines() if line.startswith("hrtml")]
    for start, extra in EXTRAS.items():
        mine = [line for line in lines if start in line.split("  #")[0]]
        assert mine, start
        assert all(extra in line.split("#", 1)[1] for line in mine), mine
