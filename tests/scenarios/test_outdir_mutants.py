"""--out .. with --overwrite from inside a proven sea run is refused and leaves everything
in place (issue 22: dropping the refusal of an out dir that holds the working directory
survived, no test ran with --out ..).  Only the public behaviour: check_target and a run."""
from __future__ import annotations

from pathlib import Path

import pytest

from scenarios.cli.adapter import run_scenario
from scenarios.cli.registry import scenario
from scenarios.cli.common import UsageError
from scenarios.cli.outdir import StagedDir, check_target

identify = scenario("identify")  # its experiment, options and presenter (scenarios.cli.registry)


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


# ------------------------------------------------ tool survivors (tools/mutants.py), in-process
import fcntl  # noqa: E402
import os  # noqa: E402
import time  # noqa: E402

from scenarios.cli.outdir import clean_stale, final_path, replace_dir  # noqa: E402
from scenarios.cli.provenance import MARKER  # noqa: E402


def test_check_target_refuses_a_file_and_a_non_empty_dir_and_uses_an_empty_one(tmp_path, monkeypatch):
    """Kills the first checks of ``check_target`` (docs/cli.md section 2): a file is refused,
    a missing or empty directory is used, a non-empty one is refused naming --overwrite, the
    working directory itself is refused even with --overwrite, a proven run inside it is not."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f").write_text("x")
    with pytest.raises(UsageError, match="not a directory"):
        check_target(tmp_path / "f", overwrite=True)
    check_target(tmp_path / "missing", overwrite=False)
    (tmp_path / "empty").mkdir()
    check_target(tmp_path / "empty", overwrite=False)
    run = _proven_run_with_a_folder(tmp_path)
    with pytest.raises(UsageError, match="--overwrite"):
        check_target(run, overwrite=False)
    check_target(run, overwrite=True)  # a proven run below the working directory: replaceable
    monkeypatch.chdir(run)
    with pytest.raises(UsageError, match="current directory"):
        check_target(Path("."), overwrite=True)


def test_staged_dir_commits_whole_with_its_record_and_no_lock(tmp_path):
    """Kills the commit path: the target appears with the written files and a marker, without
    the staging lock, no staging or .old directory is left beside it, and while staging the
    written paths' final names are the target's (``final_path``)."""
    out = tmp_path / "a" / "b"
    with StagedDir(out, what="test") as staged:
        (staged / "x.txt").write_text("1")
        assert final_path(staged / "x.txt") == str(out / "x.txt")
        assert final_path(tmp_path / "y") == str(tmp_path / "y")
        assert staged.parent == out.parent and staged.name.startswith(".b.tmp-")
        assert not out.exists()
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "x.txt"]
    assert sorted(p.name for p in out.parent.iterdir()) == ["b"]


def test_a_failed_staged_run_removes_its_staging_dir_and_the_parents_it_made(tmp_path):
    """Kills ``_discard``'s removals: after an exception nothing is left, not even the two
    parent directories the run created, while a parent that existed before stays."""
    with pytest.raises(RuntimeError):
        with StagedDir(tmp_path / "p" / "q" / "out") as staged:
            (staged / "x").write_text("1")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_overwrite_replaces_whole_and_a_non_empty_target_without_it_is_refused(tmp_path):
    """Kills ``replace_dir``'s branches: without --overwrite a non-empty target is refused and
    both stay; an empty target is replaced; with --overwrite a proven run is replaced whole
    (no file of the old run left, no .old directory left)."""
    run = _proven_run_with_a_folder(tmp_path)
    src = tmp_path / "src"
    src.mkdir()
    (src / "new.txt").write_text("n")
    with pytest.raises(UsageError, match="meanwhile"):
        replace_dir(src, run, overwrite=False, meanwhile="m")
    assert (src / "new.txt").is_file() and (run / "summary.json").is_file()
    replace_dir(src, run, overwrite=True, meanwhile="m")
    assert sorted(p.name for p in run.iterdir()) == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    empty, src2 = tmp_path / "empty", tmp_path / "src2"
    empty.mkdir()
    src2.mkdir()
    (src2 / "z").write_text("z")
    replace_dir(src2, empty, overwrite=False, meanwhile="m")
    assert [p.name for p in empty.iterdir()] == ["z"]


def test_stale_staging_dirs_are_those_without_a_held_lock(tmp_path):
    """Kills ``_stale``/``clean_stale``: a staging dir whose lock nobody holds goes, one whose
    lock is held stays, one without a lock file goes only after 60 s (docs/cli.md), and a
    directory of another target's name is never touched."""
    def staging(name, lock=True, age=0.0):
        d = tmp_path / name
        d.mkdir()
        if lock:
            (d / ".lock").write_text("")
        if age:
            t = time.time() - age
            os.utime(d, (t, t))
        return d
    dead = staging(".out.tmp-dead")
    live = staging(".out.tmp-live")
    fd = os.open(live / ".lock", os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)
    young = staging(".out.tmp-young", lock=False, age=30.0)
    old = staging(".out.tmp-old", lock=False, age=90.0)
    other = staging(".other.tmp-dead")
    try:
        removed = clean_stale(tmp_path, "out")
    finally:
        os.close(fd)
    assert sorted(p.name for p in removed) == [".out.tmp-dead", ".out.tmp-old"]
    assert not dead.exists() and not old.exists()
    assert live.is_dir() and young.is_dir() and other.is_dir()


def test_the_out_dir_has_the_permissions_of_a_plain_mkdir(tmp_path):
    """Kills the staging directory's mode changed (``0o777 & ~umask``): a run's out dir gets
    what ``mkdir`` would give it under the same umask (not ``mkdtemp``'s private 0o700), here
    with umask 0o022 and 0o002."""
    import stat
    for mask in (0o022, 0o002):
        old = os.umask(mask)
        try:
            peer = tmp_path / f"peer{mask:o}"
            peer.mkdir()
            with StagedDir(tmp_path / f"out{mask:o}") as staged:
                (staged / "x").write_text("1")
        finally:
            os.umask(old)
        assert stat.S_IMODE((tmp_path / f"out{mask:o}").stat().st_mode) == stat.S_IMODE(peer.stat().st_mode)


def test_a_staging_dir_whose_lock_cannot_be_opened_is_kept(tmp_path):
    """Kills ``_stale``'s ``except OSError`` replaced: a lock that cannot be opened for another
    reason than being absent (here a directory) leaves its staging dir alone, without error."""
    d = tmp_path / ".out.tmp-odd"
    (d / ".lock").mkdir(parents=True)
    assert clean_stale(tmp_path, "out") == [] and d.is_dir()


def test_the_staging_lock_is_readable_and_writable_by_its_owner(tmp_path):
    """Kills the lock file's mode changed (0o600): the next run opens a staging dir's
    ``.lock`` read-write to test it (``_stale``), so its owner must be able to; no one else
    needs to."""
    import stat
    with StagedDir(tmp_path / "out") as staged:
        mode = stat.S_IMODE((staged / ".lock").stat().st_mode)
        assert mode & 0o600 == 0o600 and mode & 0o177 == 0


def test_a_failed_rename_puts_the_old_run_back(tmp_path):
    """Kills the rollback of ``replace_dir`` (its ``except OSError`` and the path of the
    renamed-aside run): when the new directory cannot be renamed into place (here it is
    gone), the previous run is back under its name, whole, and the error is raised."""
    run = _proven_run_with_a_folder(tmp_path)
    before = _tree(run)
    with pytest.raises(FileNotFoundError):
        replace_dir(tmp_path / "vanished", run, overwrite=True, meanwhile="m")
    assert _tree(run) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no .old directory left


def test_an_out_dir_that_cannot_be_made_is_one_usage_error_and_leaves_nothing(tmp_path):
    """Kills ``__enter__``'s ``except OSError`` replaced: a target below a regular file cannot
    be created; the run refuses in one UsageError naming the directory, and leaves nothing."""
    (tmp_path / "file").write_text("x")
    target = tmp_path / "file" / "sub" / "out"
    with pytest.raises(UsageError, match="cannot write to output directory"):
        with StagedDir(target):
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_run_closes_its_lock_and_takes_its_settings_by_keyword(tmp_path):
    """Kills ``_release`` not closing the staging lock (the process's open files are the same
    before and after a run) and the keyword-only ``*`` of ``StagedDir`` turned into ``/``."""
    fds = len(os.listdir("/proc/self/fd"))
    for i in range(3):
        with StagedDir(tmp_path / f"out{i}") as staged:
            (staged / "x").write_text("1")
    assert len(os.listdir("/proc/self/fd")) == fds
    with pytest.raises(TypeError):
        StagedDir(tmp_path / "o", True)


# ------------------------------------ survivors of the 2026-12-24 sample (seed 1, tools/mutants.py)
@pytest.mark.parametrize("age_s, stale", [(59.5, False), (60.5, True)])
def test_an_unlocked_staging_dir_is_stale_only_after_its_60_s_grace(tmp_path, age_s, stale):
    """Kills the grace's number (``_UNLOCKED_GRACE_S`` = 60 s, its comment: a run killed between
    creating its staging dir and locking it): a lock-less ``.NAME.tmp-*`` dir 59.5 s old is a run
    still starting and stays; one 60.5 s old is removed (ages set by the dir's mtime)."""
    import os
    import time

    from scenarios.cli.outdir import clean_stale

    d = tmp_path / ".run.tmp-abc"
    d.mkdir()
    (d / "partial.npz").write_bytes(b"x")
    t = time.time() - age_s
    os.utime(d, (t, t))
    removed = clean_stale(tmp_path, "run")
    assert (removed == [d]) is stale and d.exists() is not stale


def test_the_refusal_names_what_the_non_empty_out_dir_holds(tmp_path):
    """Kills a dropped/added ``not`` in check_target's message: a proven earlier run is
    'another sea run', a folder with a file of one's own is 'other files'."""
    run = _proven_run_with_a_folder(tmp_path)
    with pytest.raises(UsageError, match="another sea run"):
        check_target(run, overwrite=False)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my notes")
    with pytest.raises(UsageError, match="other files"):
        check_target(mine, overwrite=False)


def test_an_unwritable_parent_is_one_line_with_the_reason_not_the_exception(tmp_path):
    """Kills ``exc.strerror or exc`` -> ``and`` in StagedDir.__enter__: the message carries the
    OS's reason, not the exception's repr ('[Errno 17] ...')."""
    blocker = tmp_path / "file"  # a parent that is a file: no user, root included, can write under it
    blocker.write_text("not a directory")
    with pytest.raises(UsageError) as info:
        with StagedDir(blocker / "out", what="a test"):
            pass
    msg = str(info.value)
    assert msg.startswith("cannot write to output directory") and "\n" not in msg
    reason = msg.rsplit(": ", 1)[1]
    assert reason and "[Errno" not in msg and not reason.startswith("[")  # the OS's words, e.g. "File exists"


def test_a_stale_entry_that_cannot_be_removed_neither_stops_the_run_nor_is_followed(tmp_path):
    """Kills ``clean_stale``'s ``rmtree(d, ignore_errors=True)`` made ``False``: a stale
    ``.out.tmp-*`` entry that rmtree refuses (a symbolic link to a directory, lock-less and 90 s
    old through its target) raises nothing, the directory it points to keeps its files (rmtree
    never follows a link), and the real stale staging dir beside it is still removed."""
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "data.txt").write_text("keep")
    link = tmp_path / ".out.tmp-link"
    link.symlink_to(victim, target_is_directory=True)
    dead = tmp_path / ".out.tmp-dead"
    dead.mkdir()
    (dead / ".lock").write_text("")
    t = time.time() - 90.0
    os.utime(victim, (t, t))
    clean_stale(tmp_path, "out")
    assert (victim / "data.txt").read_text() == "keep" and not dead.exists()


def test_an_old_run_that_cannot_be_removed_does_not_fail_the_replacement(tmp_path):
    """Kills ``replace_dir``'s ``rmtree(old, ignore_errors=True)`` made ``False``: the old run
    holds a file no one may delete (``chattr +i``, which even root must undo first); once the
    new output is in place, the leftover old run is no error: the target is the new run and
    the old files wait in the ``.run.old-*`` directory beside it.  Skipped where the
    immutable flag cannot be set (not root, or a file system without it)."""
    import shutil
    import subprocess
    run = _proven_run_with_a_folder(tmp_path)
    pinned = run / "figures" / "a.png"
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(pinned)], capture_output=True).returncode != 0:
        pytest.skip("cannot set the immutable flag here (chattr +i needs root and ext2/3/4, xfs, btrfs)")
    try:
        src = tmp_path / "src"
        src.mkdir()
        (src / "new.txt").write_text("n")
        replace_dir(src, run, overwrite=True, meanwhile="m")
        assert sorted(p.name for p in run.iterdir()) == ["new.txt"]
        (old,) = tmp_path.glob(".run.old-*")
        assert (old / "d" / "figures" / "a.png").read_bytes() == b"png"
    finally:
        for p in tmp_path.rglob("a.png"):
            subprocess.run([chattr, "-i", str(p)], capture_output=True)
