"""Output directories as one unit: a run's files appear together or not at all.

A run writes into a fresh temporary directory beside its target,
``PARENT/.NAME.tmp-XXXXXXXX``, and renames it to ``PARENT/NAME`` when every file is
written (docs/cli.md, "Output directories").  So:

* an interrupted, killed or failed run leaves no part of its output under ``NAME``
  (and no empty ``NAME``, nor parent directories it created);
* a target that is not empty is refused unless ``--overwrite``, which replaces it
  whole (never a mix of two runs' files), and only when every path in it is proven
  sea output by the file record of a run's ``.sea-output`` marker
  (:mod:`scenarios.cli.provenance`); anything else is refused naming the foreign files,
  checked when the run starts and again just before the old directory goes;
* the temporary directory holds an ``flock``-ed ``.lock`` while its run lives; a
  temporary directory of a killed run (no lock held) is removed by the next run
  into the same target;
* two runs into one target: the first to finish wins, the second fails with one
  line and leaves nothing (with ``--overwrite`` the last one replaces the first whole).

Summaries written while staging name the final paths (:func:`final_path`).
"""
from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
import time
from pathlib import Path

from .common import UsageError
from .provenance import MARKER, describe_foreign, foreign_paths, write_record

__all__ = ["MARKER", "StagedDir", "check_target", "check_replaceable", "replace_dir", "final_path", "clean_stale"]

#: A temporary directory without a lock file (killed between creating it and locking) is stale after this, s.
_UNLOCKED_GRACE_S = 60.0
_active: dict[Path, Path] = {}  # staging dir -> final target, for final_path


def final_path(p: Path | str) -> str:
    """``p`` with a staging directory replaced by the target it will be renamed to."""
    p = Path(p)
    for tmp, target in _active.items():
        try:
            return str(target / p.relative_to(tmp))
        except ValueError:
            continue
    return str(p)


def check_target(target: Path, overwrite: bool) -> None:
    """Refuse a target that would be mixed or clobbered; ``UsageError`` names ``--overwrite``."""
    if target.exists() and not target.is_dir():
        raise UsageError(f"--out {str(target)!r} exists and is not a directory")
    if not target.is_dir() or not any(target.iterdir()):
        return
    if not overwrite:
        foreign = foreign_paths(target)
        raise UsageError(f"--out {str(target)!r} is not empty (it holds "
                         f"{'another sea run' if not foreign else 'other files'}); "
                         "choose a new directory, or pass --overwrite to replace it whole")
    cwd = Path.cwd().resolve()
    if target.resolve() == cwd or target.resolve() in cwd.parents:
        raise UsageError(f"--out {str(target)!r} is the current directory or holds it; --overwrite will not "
                         "replace it")
    check_replaceable(target)


def check_replaceable(target: Path) -> None:
    """Refuse to delete ``target`` unless every path in it is proven a sea run's own."""
    foreign = foreign_paths(target)
    if foreign:
        raise UsageError(f"--out {str(target)!r} holds files no sea run wrote or that changed since "
                         f"({describe_foreign(foreign)}): --overwrite replaces only a previous sea run's own "
                         "files; move them away or choose another --out")


def replace_dir(src: Path, target: Path, overwrite: bool, *, meanwhile: str) -> None:
    """Rename ``src`` to ``target``; a non-empty ``target`` (with ``overwrite``, and proven
    sea output once more) goes only after ``src`` is in its place."""
    old = None
    if target.is_dir() and any(target.iterdir()):
        if not overwrite:
            raise UsageError(f"--out {str(target)!r} was written by another run meanwhile; {meanwhile}")
        check_replaceable(target)  # again: files may have been added while this run ran
        old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.old-"))
        os.rename(target, old / "d")
    elif target.is_dir():
        target.rmdir()
    try:
        os.rename(src, target)
    except OSError:
        if old is not None:
            os.rename(old / "d", target)
            shutil.rmtree(old, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def clean_stale(parent: Path, name: str) -> list[Path]:
    """Remove ``.NAME.tmp-*`` directories in ``parent`` whose run is gone (lock not held)."""
    removed = []
    for d in parent.glob(f".{name}.tmp-*"):
        if d.is_dir() and _stale(d):
            shutil.rmtree(d, ignore_errors=True)
            removed.append(d)
    return removed


def _stale(d: Path) -> bool:
    try:
        fd = os.open(d / ".lock", os.O_RDWR)
    except FileNotFoundError:
        try:
            return time.time() - d.stat().st_mtime > _UNLOCKED_GRACE_S
        except OSError:
            return False
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False  # a live run holds it
    finally:
        os.close(fd)
    return True


def _missing_parents(p: Path) -> list[Path]:
    out = []
    for q in p.parents:
        if q.exists():
            break
        out.append(q)
    return out


class StagedDir:
    """``with StagedDir(target, overwrite, what) as tmp:`` write into ``tmp``; on a clean
    exit it becomes ``target`` (atomically by rename), on any exception it is removed."""

    def __init__(self, target: Path | str, *, overwrite: bool = False, what: str = "sea"):
        self.target = Path(target).absolute()
        self.overwrite = overwrite
        self.what = what
        check_target(self.target, overwrite)
        self.tmp: Path | None = None
        self._lock_fd: int | None = None
        self._made: list[Path] = []

    def __enter__(self) -> Path:
        parent = self.target.parent
        self._made = _missing_parents(self.target)
        try:
            parent.mkdir(parents=True, exist_ok=True)
            clean_stale(parent, self.target.name)
            self.tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{self.target.name}.tmp-"))
            os.chmod(self.tmp, 0o777 & ~_umask())
            self._lock_fd = os.open(self.tmp / ".lock", os.O_RDWR | os.O_CREAT, 0o600)
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX)
        except OSError as exc:
            self._discard()
            raise UsageError(f"cannot write to output directory {str(self.target)!r}: "
                             f"{exc.strerror or exc}") from None
        _active[self.tmp] = self.target
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None:
            self._discard()
            return False
        try:
            self._commit()
        except BaseException:
            self._discard()
            raise
        return False

    def _commit(self) -> None:
        os.unlink(self.tmp / ".lock")
        write_record(self.tmp, self.what)
        replace_dir(self.tmp, self.target, self.overwrite, meanwhile="nothing written (pass --overwrite to "
                                                                        "replace it)")
        self._release()

    def _release(self) -> None:
        # the mapping stays after a failure: the one-line error names the final path
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def _discard(self) -> None:
        """Remove the staging directory and the parents this run created."""
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
        self._release()
        for q in self._made:  # innermost first
            try:
                q.rmdir()
            except OSError:
                break


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
