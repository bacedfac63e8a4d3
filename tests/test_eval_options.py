"""Bad `hrtml eval` / `hrtml report` options: one `error:` line, exit 2, before any work."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from hrtml_core.cli import make_app

runner = CliRunner()


def assert_one_error_line(result, says: str) -> None:
    """Exit 2 and one `error:` line that says what was wrong."""
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert lines == [lines[0]] and lines[0].startswith("error: ") and says in lines[0], lines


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
    assert_one_error_line(result, says)
    assert not db.exists()  # nothing was started


def test_report_with_an_empty_out_is_refused(tmp_path: Path) -> None:
    result = runner.invoke(make_app(), ["report", str(tmp_path / "none.db"), "--out", ""])
    assert result.exit_code == 2 and result.output.startswith("error: --out is empty")


# ------------------------------------------------------ a read-only store ----

def _as_someone_else() -> list[str] | None:
    """A command prefix that drops root (file permissions do not stop root); None when root
    cannot hand the run to a user who may read this checkout (a clone in a folder only
    root may enter, as `mktemp -d` makes)."""
    import os
    import shutil
    import subprocess
    import sys

    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        return None
    prefix = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
    probe = subprocess.run([*prefix, sys.executable, "-c", "import hrtml_core.cli"],
                           capture_output=True, timeout=120, check=False)
    return prefix if probe.returncode == 0 else None


def _eval_on(db: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[int, str]:
    """`hrtml eval` on `db` as a user other than the store's owner: its exit status and
    stderr. Run as that user where it can be; else (root, with a checkout nobody else may
    read) in this process, with permissions read from the mode bits as for that user."""
    import os
    import subprocess
    import sys

    args = ["eval", "--db", str(db), "--layouts", "easy", "--modes", "passive",
            "--participants", "2", "--seconds", "5", "--quiet"]
    prefix = _as_someone_else()
    if prefix is not None:
        done = subprocess.run([*prefix, sys.executable, "-m", "hrtml_core.cli", *args],
                              capture_output=True, text=True, timeout=120, check=False)
        return done.returncode, done.stderr

    def others_may(path: str | Path, mode: int) -> bool:  # the "other" permission bits
        bits = os.stat(path).st_mode
        return all(not mode & flag or bits & other for flag, other in (
            (os.R_OK, 0o004), (os.W_OK, 0o002), (os.X_OK, 0o001)))

    monkeypatch.setattr(os, "access", others_may)
    result = runner.invoke(make_app(), args)
    return result.exit_code, result.stderr


@pytest.mark.parametrize("what", ["file", "folder"])
def test_a_read_only_store_is_one_error_before_any_trial(tmp_path: Path, what: str,
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    import os
    import shutil
    import tempfile

    from hrtml_core.store import Store

    folder = Path(tempfile.mkdtemp(prefix="hrtml-ro-", dir="/tmp"))  # others may enter
    db = folder / "eval.db"
    Store(db).close()
    os.chmod(db, 0o444 if what == "file" else 0o666)
    os.chmod(folder, 0o555 if what == "folder" else 0o777)
    try:
        status, stderr = _eval_on(db, monkeypatch)
    finally:
        os.chmod(folder, 0o755)
        shutil.rmtree(folder)
    assert status == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --db {db}"), lines
    assert ("read-only" if what == "file" else "cannot write in the folder") in lines[0]


# ---------------------------------------------- the same errors in llm check ----

@pytest.mark.parametrize("spec", ["openai/gpt-4o", "openai/", "/", "litellm:", "rules:arg",
                                  "no-such-backend", " "])
def test_llm_check_gives_the_error_eval_gives(tmp_path: Path, monkeypatch, spec: str) -> None:
    for name in ("OPENAI_API_KEY", "HRTML_LLM_BASE_URL", "HRTML_LLM"):
        monkeypatch.delenv(name, raising=False)
    checked = runner.invoke(make_app(), ["llm", "check", "--llm", spec])
    evaluated = runner.invoke(make_app(), ["eval", "--llm", spec, "--db",
                                           str(tmp_path / "x.db"), "--quiet"])
    assert checked.exit_code == evaluated.exit_code == 2, (checked.output, evaluated.output)
    assert checked.output.startswith("error: ") and len(checked.output.splitlines()) == 1
    assert checked.output == evaluated.output


def test_local_models_run_one_worker_unless_told(monkeypatch) -> None:
    from hrtml_core.cli.common import one_model_per_worker
    from hrtml_core.plugins import get_plugin_manager

    pm = get_plugin_manager()
    assert one_model_per_worker("local", pm) and one_model_per_worker("local+rules", pm)
    assert not one_model_per_worker("rules", pm)
    assert not one_model_per_worker("openai/gpt-4o", pm)
    for command, says in (("eval", "but 1 for --llm local and local+rules"),
                          ("calibrate", "1 for --llm local and local+rules")):
        shown = runner.invoke(make_app(), [command, "--help"], env={"COLUMNS": "300"}).output
        assert says in " ".join(shown.replace("│", " ").split()), command


# ------------------------------------------------------- hrtml calibrate ----

@pytest.mark.parametrize(("args", "says"), [
    (["--budget", "0"], "--budget must be 1 to"),
    (["--budget", "99999999999999999999"], "--budget must be 1 to"),
    (["--participants", "0"], "--participants must be 1 to"),
    (["--validate-participants", "0"], "--validate-participants must be 1 to"),
    (["--workers", "0"], "--workers must be 1 to"),
    (["--seconds", "nan"], "--seconds must be a number above 0"),
    (["--seconds", "1e-9"], "shorter than one tick"),
    (["--llm", ""], "--llm is empty"),
    (["--llm", "rules:arg"], "rules takes no argument"),
    (["--out", ""], "is a folder"),
    (["--knobs", "no.such"], "no.such"),
])
def test_bad_calibrate_options_are_one_line_like_eval(tmp_path: Path, args, says) -> None:
    out = tmp_path / "fitted.json"
    result = runner.invoke(make_app(), ["calibrate", "--quiet", "--out", str(out), *args])
    assert_one_error_line(result, says)
    assert not out.exists()


def test_layout_names_in_evals_tables_are_printed_as_plain_text(tmp_path: Path) -> None:
    """A layout file's name reaches the terminal without its escapes, and rich markup in
    it is shown, not obeyed."""
    example = Path(__file__).resolve().parents[1] / "examples" / "my.layout"
    name = "\x1b]0;pwned\x07[bold red]k\x1b[2J"
    path = tmp_path / f"{name}.layout"
    path.write_text(example.read_text())
    result = runner.invoke(make_app(), [
        "eval", "--layouts", str(path), "--modes", "passive", "--participants", "1",
        "--seconds", "5", "--workers", "1", "--db", str(tmp_path / "e.db"), "--quiet"],
        env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "\x1b" not in result.stdout and "\x07" not in result.stdout
    assert "[bold red]k" in result.stdout  # the markup is printed as the name's text
