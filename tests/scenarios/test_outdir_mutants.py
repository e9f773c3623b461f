"""--out .. with --overwrite from inside a proven sea run is refused and leaves everything
in place (issue 22: dropping the refusal of an out dir that holds the working directory
survived, no test ran with --out ..).  Only the public behaviour: check_target and a run."""
from __future__ import annotations

from pathlib import Path

import pytest

from scenarios import identify
from scenarios.adapter import run_scenario
from scenarios.common import UsageError
from scenarios.outdir import StagedDir, check_target


def _proven_run_with_a_folder(tmp_path: Path) -> Path:
    """A previous sea run's own output (so --overwrite may replace it) with a sub-folder."""
    out = tmp_path / "run"
    with StagedDir(out, what="an earlier run") as staged:
        (staged / "figures").mkdir()
        (staged / "figures" / "a.png").write_bytes(b"png")
        (staged / "summary.json").write_text("{}")
    return out


def _tree(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


def test_a_parent_of_the_working_directory_is_refused_even_when_it_is_proven_output(tmp_path, monkeypatch):
    out = _proven_run_with_a_folder(tmp_path)
    monkeypatch.chdir(tmp_path)
    check_target(out, overwrite=True)  # the control: from outside, it is a replaceable sea run
    monkeypatch.chdir(out / "figures")
    with pytest.raises(UsageError):
        check_target(Path("..").resolve(), overwrite=True)
    with pytest.raises(UsageError):
        check_target(Path(".."), overwrite=True)


def test_a_run_with_out_dotdot_leaves_everything_in_place(tmp_path, monkeypatch, capsys):
    out = _proven_run_with_a_folder(tmp_path)
    before = _tree(tmp_path)
    monkeypatch.chdir(out / "figures")
    assert run_scenario(identify, ["--duration", "4", "--passes", "1", "--out", "..", "--overwrite"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0], err
    assert _tree(tmp_path) == before  # nothing replaced, nothing staged beside it
    assert Path.cwd() == (out / "figures").resolve() and Path.cwd().is_dir()
