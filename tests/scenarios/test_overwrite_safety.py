"""--overwrite deletes only what a sea run wrote (issue 17, defect 1; docs/cli.md section 2).

The reported case: a folder with a hand-made ``summary.json`` (``{}``) or ``.sea-output``
was taken for sea output and deleted whole.  Now a run's marker records every file it
wrote (size, SHA-256) under a digest, and ``--overwrite`` replaces only a directory
every path of which that record proves.  The property test builds random trees of
sea runs, foreign files, edited runs, nested runs and symlinks, overwrites every
directory in them, and checks that no path a person made or changed is gone.
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios.cli.common import UsageError
from scenarios.cli.outdir import MARKER, StagedDir
from scenarios.cli.provenance import foreign_paths, read_record

ROOT = Path(__file__).resolve().parents[2]


def _sea(*argv, cwd=None):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *argv], capture_output=True, text=True,
                          cwd=cwd, env=dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl"), timeout=300)


def _run(target: Path, files: dict, overwrite=False) -> None:
    with StagedDir(target, overwrite=overwrite, what="test") as d:
        for rel, data in files.items():
            (d / rel).parent.mkdir(parents=True, exist_ok=True)
            (d / rel).write_bytes(data)


def test_the_reported_case_a_summary_json_of_ones_own_is_kept(tmp_path):
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    (legacy / "summary.json").write_text("{}")
    (legacy / "precious.txt").write_text("precious")
    r = _sea("run", "identify", "--quick", "--out", str(legacy), "--overwrite")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "precious.txt" in r.stderr and "summary.json" in r.stderr
    assert (legacy / "precious.txt").read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["legacy"]  # no staging dir left


@pytest.mark.parametrize("marker", ["{}\n", '{"written_by": "sea run identify"}\n'])
def test_a_hand_made_marker_proves_nothing(tmp_path, marker):
    d = tmp_path / "d"
    d.mkdir()
    (d / MARKER).write_text(marker)
    (d / "Documents").mkdir()
    (d / ".bashrc").write_text("alias ll='ls -l'")
    with pytest.raises(UsageError, match=r"no sea run wrote .*\.bashrc"):
        _run(d, {"x": b"1"}, overwrite=True)
    assert (d / ".bashrc").is_file() and (d / "Documents").is_dir()


def test_a_forged_record_with_a_broken_digest_proves_nothing(tmp_path):
    d = tmp_path / "d"
    _run(d, {"a.txt": b"sea"})
    (d / "mine.txt").write_text("mine")
    text = (d / MARKER).read_text().replace('"files": {', '"files": {"mine.txt": {"size": 4, "sha256": "x"}, ')
    (d / MARKER).write_text(text)
    assert read_record(d) is None
    with pytest.raises(UsageError, match="mine.txt"):
        _run(d, {"b": b"2"}, overwrite=True)
    assert (d / "mine.txt").read_text() == "mine"


def test_a_run_is_replaced_but_not_when_a_file_was_added_or_edited(tmp_path):
    d = tmp_path / "d"
    _run(d, {"summary.json": b"{}", "sub/model.npz": b"m"})
    assert foreign_paths(d) == []
    (d / "sub" / "notes.txt").write_text("my notes")
    with pytest.raises(UsageError, match=r"sub/notes\.txt"):
        _run(d, {"new": b"1"}, overwrite=True)
    (d / "sub" / "notes.txt").unlink()
    (d / "summary.json").write_text('{"edited": true}')
    with pytest.raises(UsageError, match=r"summary\.json"):
        _run(d, {"new": b"1"}, overwrite=True)
    (d / "summary.json").write_text("{}")  # back as the run wrote it: proven again
    _run(d, {"new": b"1"}, overwrite=True)
    assert sorted(p.name for p in d.iterdir()) == [MARKER, "new"]


def test_a_file_added_while_the_run_ran_stops_the_replacement(tmp_path):
    d = tmp_path / "d"
    _run(d, {"a": b"1"})
    staged = StagedDir(d, overwrite=True, what="test")
    tmp = staged.__enter__()
    (tmp / "b").write_bytes(b"2")
    (d / "added-meanwhile.txt").write_text("x")  # checked again at the end, not only at the start
    with pytest.raises(UsageError, match="added-meanwhile"):
        staged.__exit__(None, None, None)
    assert (d / "added-meanwhile.txt").is_file() and (d / "a").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


def test_a_run_into_a_folder_of_an_earlier_reproduce(tmp_path):
    """results/identify of a reproduce is proven by results' record; after a run replaced
    it, by the run's own; results can then still be replaced whole."""
    res = tmp_path / "results"
    _run(res, {"REPORT.md": b"r", "identify/summary.json": b"{}", "classify/model.npz": b"m"})
    _run(res / "identify", {"summary.json": b'{"new": 1}'}, overwrite=True)
    assert foreign_paths(res) == []
    (res / "identify" / "mine.txt").write_text("mine")
    assert foreign_paths(res) == ["identify/mine.txt"]
    with pytest.raises(UsageError, match="identify/mine.txt"):
        _run(res, {"x": b"1"}, overwrite=True)


def test_a_symlink_is_foreign_and_its_target_survives(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "thesis.tex").write_text("years")
    d = tmp_path / "d"
    _run(d, {"a": b"1"})
    (d / "link").symlink_to(outside, target_is_directory=True)
    with pytest.raises(UsageError, match="link"):
        _run(d, {"b": b"2"}, overwrite=True)
    assert (outside / "thesis.tex").read_text() == "years"


# -- the property: random trees, every directory overwritten, nothing foreign lost ----------

def _build(rng: np.random.Generator, root: Path) -> dict[Path, bytes | None]:
    """A random tree; returns every path a person made or changed (None for a directory)."""
    foreign: dict[Path, bytes | None] = {}
    root.mkdir()
    outside = root.parent / f"{root.name}-outside"
    outside.mkdir()
    (outside / "kept.txt").write_bytes(b"outside")
    foreign[outside / "kept.txt"] = b"outside"
    for i in range(int(rng.integers(2, 6))):
        kind = "clean-run" if i == 0 else rng.choice(["foreign-file", "foreign-dir", "run", "run", "link"])
        p = root / f"e{i}"
        if kind == "foreign-file":
            p.write_bytes(b"f%d" % i)
            foreign[p] = b"f%d" % i
        elif kind == "foreign-dir":
            p.mkdir()
            foreign[p] = None
            if rng.random() < 0.5:
                (p / "summary.json").write_text("{}")
                foreign[p / "summary.json"] = b"{}"
        elif kind == "link":
            p.symlink_to(outside if rng.random() < 0.5 else outside / "kept.txt")
            foreign[p] = None
        else:
            files = {f"f{j}" if rng.random() < 0.6 else f"s{j}/f{j}": b"sea%d" % j
                     for j in range(int(rng.integers(1, 4)))}
            _run(p, files)
            if kind == "run":
                _spoil(rng, p, files, foreign)
    return foreign


def _spoil(rng, run: Path, files: dict, foreign: dict) -> None:
    """Sometimes change a run the way a person would."""
    u = rng.random()
    rel = sorted(files)[0]
    if u < 0.2:
        (run / "mine.txt").write_bytes(b"mine")
        foreign[run / "mine.txt"] = b"mine"
    elif u < 0.35:  # an edit that keeps the size: only the hash tells
        edited = (run / rel).read_bytes().upper()
        (run / rel).write_bytes(edited)
        foreign[run / rel] = edited
    elif u < 0.5:  # a recorded name now a link to a person's file
        (run / rel).unlink()
        (run / rel).symlink_to(run.parent.parent / f"{run.parent.name}-outside" / "kept.txt")
        foreign[run / rel] = None
    elif u < 0.65 and "/" in rel:
        _run(run / rel.split("/")[0], {"inner": b"nested run"}, overwrite=True)
    elif u < 0.75:
        (run / MARKER).write_text("{}\n")  # a marker replaced by hand: the run is no longer proven
        foreign[run / MARKER] = b"{}\n"


def _intact(foreign: dict) -> list[Path]:
    lost = []
    for p, data in foreign.items():
        if not os.path.lexists(p) or (data is not None and not p.is_symlink() and p.read_bytes() != data):
            lost.append(p)
    return lost


@pytest.mark.parametrize("seed", range(40))
def test_overwrite_never_deletes_a_path_no_sea_run_wrote(tmp_path, seed):
    rng = np.random.default_rng(seed)
    root = tmp_path / "home"
    foreign = _build(rng, root)
    targets = [Path(dp) for dp, _, _ in os.walk(root)]
    replaced = 0
    for t in sorted(targets, key=lambda p: -len(p.parts)):  # deepest first, root last
        if not t.is_dir() or t.is_symlink():
            continue
        try:
            _run(t, {"new.txt": b"new"}, overwrite=True)
            replaced += 1
        except UsageError:
            pass
        assert _intact(foreign) == [], f"seed {seed}: {t} took foreign paths with it"
    # not vacuous: the clean run e0 (and its subfolders) was replaced; the home folder, never a
    # sea run's, was refused
    assert replaced >= 1 and (root / "e0" / "new.txt").read_bytes() == b"new"
    assert not (root / MARKER).exists()
