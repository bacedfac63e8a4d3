"""Bad `hrtml eval` / `hrtml report` options: one `error:` line, exit 2, before any work."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from hrtml_core.cli import make_app

runner = CliRunner()


@pytest.mark.parametrize(("args", "says"), [
    (["--participants", "0"], "--participants must be 1 to"),
    (["--participants", "99999999999999999999"], "--participants"),
    (["--participants", "-3"], "--participants must be 1 to"),
    (["--seconds", "nan"], "--seconds must be a number above 0"),
    (["--seconds", "inf"], "--seconds must be a number above 0"),
    (["--seconds", "1e308"], "--seconds must be a number above 0"),
    (["--seconds", "-1"], "--seconds must be a number above 0"),
    (["--seconds", "1e-9"], "shorter than one tick"),
    (["--workers", "0"], "--workers must be 1 to"),
    (["--workers", "1000"], "--workers must be 1 to"),
    (["--llm", ""], "--llm is empty"),
    (["--llm", "   "], "--llm is empty"),
    (["--layouts", ","], "--layouts is empty"),
])
def test_bad_eval_options_are_one_line_before_any_trial(tmp_path: Path, args, says) -> None:
    db = tmp_path / "x.db"
    result = runner.invoke(make_app(), ["eval", "--db", str(db), "--quiet", *args])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert lines == [lines[0]] and lines[0].startswith("error: ") and says in lines[0], lines
    assert not db.exists()  # nothing was started


def test_report_with_an_empty_out_is_refused(tmp_path: Path) -> None:
    result = runner.invoke(make_app(), ["report", str(tmp_path / "none.db"), "--out", ""])
    assert result.exit_code == 2 and result.output.startswith("error: --out is empty")
