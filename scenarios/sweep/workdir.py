"""A sweep's output directory: the out-dir rules of ``sea run`` with resume as a safe case.

``sea sweep --out NAME`` (docs/cli.md section 2):

* NAME absent or empty: the sweep works in ``PARENT/.NAME.sweep-KEY`` (KEY: a hash
  of the spec's tasks), journal included, and that folder is renamed to NAME when
  every task has finished and the tables and figures are written;
* interrupted or failed: the working folder stays (it holds every finished task's
  journal line) and the same command resumes it; a folder with no finished task is
  removed, with the parents the sweep made;
* NAME a finished sweep of the same spec: resumed in place (failed tasks retried,
  tables written again);
* NAME anything else that is not empty: refused, or with ``--overwrite`` replaced
  whole at the end, only when every path in it is proven sea output
  (:mod:`scenarios.cli.provenance`); when NAME is a sweep of another spec (more seeds, a
  wider grid), its journal seeds the new one, so the tasks both ask for are not run
  again (a task's key holds all its parameters and the code version).

Two sweeps of one spec cannot share a working folder: it is ``flock``-ed while one runs.
"""
from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path

from ..cli.common import UsageError
from ..cli.outdir import check_target, replace_dir
from ..cli.provenance import read_record, write_record

__all__ = ["SweepDir", "JOURNAL"]

JOURNAL = "journal.jsonl"


class SweepDir:
    """``with SweepDir(out, spec_key, overwrite=...) as work:`` run the sweep in ``work``."""

    def __init__(self, target: Path | str, spec_key: str, *, overwrite: bool = False):
        self.target = Path(target).absolute()
        self.spec_key = spec_key
        self.overwrite = overwrite
        rec = read_record(self.target) if self.target.is_dir() else None
        sweep = rec is not None and rec.get("kind") == "sweep"
        self.in_place = sweep and rec.get("spec") == spec_key
        if not self.in_place:
            check_target(self.target, overwrite)
        self._reuse = self.target / JOURNAL if sweep and not self.in_place else None
        self.work = self.target if self.in_place else \
            self.target.parent / f".{self.target.name}.sweep-{spec_key[:12]}"
        self._fd: int | None = None
        self._made: list[Path] = []

    def __enter__(self) -> Path:
        try:
            if not self.in_place:
                self._made = [q for q in self.work.parents if not q.exists()]  # innermost first
                self.work.mkdir(parents=True, exist_ok=True)
            self._fd = os.open(self.work, os.O_RDONLY)
        except OSError as exc:
            raise UsageError(f"cannot write to output directory {str(self.target)!r}: "
                             f"{exc.strerror or exc}") from None
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._fd)
            raise UsageError(f"another sea sweep of this spec is running into {str(self.target)!r}; "
                             "wait for it, or choose another --out") from None
        journal = self.work / JOURNAL
        if self._reuse is not None and self._reuse.is_file() and not journal.exists():
            shutil.copyfile(self._reuse, journal)
        return self.work

    def seal(self) -> None:
        """Record every file now in the working folder (the journal by name: it grows)."""
        write_record(self.work, "sea sweep", kind="sweep", append=(JOURNAL,), extra=dict(spec=self.spec_key))

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                self.seal()
                if not self.in_place:
                    self._commit()
            elif not self.in_place:
                self._keep_or_discard()
        finally:
            if self._fd is not None:
                os.close(self._fd)
                self._fd = None
        return False

    def _keep_or_discard(self) -> None:
        journal = self.work / JOURNAL
        if journal.is_file() and journal.stat().st_size > 0:
            try:
                self.seal()
            except OSError:  # a full disk: the journal is kept all the same
                pass
            return
        shutil.rmtree(self.work, ignore_errors=True)
        for q in self._made:  # innermost first
            try:
                q.rmdir()
            except OSError:
                break

    def _commit(self) -> None:
        replace_dir(self.work, self.target, self.overwrite,
                    meanwhile=f"the sweep is in {str(self.work)!r} (pass --overwrite to replace it)")
