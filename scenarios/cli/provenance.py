"""What a sea run wrote, proven: the file record in every output directory's marker.

Every output directory holds ``.sea-output``, a JSON record of the run that wrote it
(``run_id``, who wrote it, and every file with its size and SHA-256 and every
directory) sealed by a digest over that content (docs/cli.md section 2).  ``--overwrite``
deletes a directory only when :func:`foreign_paths` finds nothing in it that the
record does not name with the same size and hash, so a hand-made marker (``{}``), a
``summary.json`` of one's own, a file added to a run's folder or a symlink is never
taken for sea output.

A subdirectory with a valid marker of its own (a run written into a folder of an
earlier ``sea reproduce``) is proven by its own record; a directory without one by the
nearest ancestor's record that names its files.  Files the record marks ``append``
(a sweep's journal, which grows after the record is written) are proven by name.
"""
from __future__ import annotations

import hashlib
import json
import os
import stat
import uuid
from pathlib import Path

__all__ = ["MARKER", "FORMAT", "write_record", "read_record", "foreign_paths", "describe_foreign"]

MARKER = ".sea-output"
FORMAT = 2
_LOCK = ".lock"  # a staging directory's lock file, removed before the record is written


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _digest(body: dict) -> str:
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _walk(root: Path, descend=lambda rel, path: True):
    """(relative path, lstat result, path) of every entry below ``root``, links not
    followed; a directory is entered when ``descend(rel, path)`` says so."""
    stack = [("", root)]
    while stack:
        rel, d = stack.pop()
        with os.scandir(d) as it:
            for e in it:
                r, p = f"{rel}{e.name}", Path(e.path)
                st = e.stat(follow_symlinks=False)
                yield r, st, p
                if stat.S_ISDIR(st.st_mode) and descend(r, p):
                    stack.append((r + "/", p))


def write_record(directory: Path, what: str, *, kind: str = "run", append: tuple[str, ...] = (),
                 extra: dict | None = None, run_id: str | None = None) -> dict:
    """Record every file and directory now below ``directory`` into its marker (written
    atomically); ``append`` names files proven by name only.  Returns the record."""
    files, dirs = {}, []
    for rel, st, _ in sorted(_walk(directory), key=lambda x: x[0]):
        if rel in (MARKER, _LOCK) or rel.startswith(MARKER + ".tmp"):
            continue
        if stat.S_ISDIR(st.st_mode):
            dirs.append(rel)
        elif stat.S_ISREG(st.st_mode):
            files[rel] = dict(append=True) if rel in append else dict(size=st.st_size,
                                                                       sha256=_sha256(directory / rel))
    for rel in append:
        files.setdefault(rel, dict(append=True))
    body = dict(format=FORMAT, kind=kind, written_by=what, run_id=run_id or uuid.uuid4().hex, files=files,
                dirs=dirs, **(extra or {}))
    record = dict(body, digest=_digest(body))
    tmp = directory / f"{MARKER}.tmp-{os.getpid()}"
    tmp.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, directory / MARKER)
    return record


def read_record(directory: Path) -> dict | None:
    """The marker's record if it is one a sea run wrote (right format, digest intact)."""
    p = Path(directory) / MARKER
    try:
        if not stat.S_ISREG(os.lstat(p).st_mode):
            return None
        record = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        return None
    body = {k: v for k, v in record.items() if k != "digest"}
    if record.get("digest") != _digest(body) or not isinstance(body.get("files"), dict):
        return None
    return record


def _covering(directory: Path) -> tuple[dict, str] | None:
    """The record that speaks for ``directory``: its own, or the nearest ancestor's whose
    record names ``directory`` (with the prefix of its entries)."""
    own = read_record(directory)
    if own is not None:
        return own, ""
    d = Path(directory).absolute()
    for anc in d.parents:
        rec = read_record(anc)
        if rec is not None:
            prefix = d.relative_to(anc).as_posix() + "/"
            return (rec, prefix) if prefix[:-1] in rec.get("dirs", ()) else None
    return None


def foreign_paths(directory: Path) -> list[str]:
    """Paths below ``directory`` (relative, sorted) that no sea run's record proves: not
    named, changed since, a link or another special file.  Empty means every entry is a
    sea run's own and ``directory`` may be replaced whole."""
    directory = Path(directory)
    cover = _covering(directory)
    if cover is None:
        return sorted(e.name for e in os.scandir(directory))
    return sorted(_check(directory, *cover))


def _check(root: Path, record: dict, prefix: str) -> list[str]:
    files, dirs = record["files"], set(record.get("dirs", ()))
    bad = []

    def descend(r: str, path: Path) -> bool:
        sub = read_record(path)
        if sub is not None:  # a later run into this folder: proven by its own record
            bad.extend(f"{r}/{x}" for x in _check(path, sub, ""))
            return False
        if prefix + r in dirs:
            return True
        bad.append(r + "/")
        return False

    for r, st, path in _walk(root, descend):
        if stat.S_ISDIR(st.st_mode) or (r == MARKER and not prefix):
            continue
        if not _proven(path, st, files.get(prefix + r)):
            bad.append(r)
    return bad


def _proven(path: Path, st: os.stat_result, entry: dict | None) -> bool:
    if entry is None or not stat.S_ISREG(st.st_mode):
        return False
    if entry.get("append"):
        return True
    return entry.get("size") == st.st_size and entry.get("sha256") == _sha256(path)


def describe_foreign(paths: list[str], most: int = 4) -> str:
    """``a.txt, b/ and 3 more`` for a one-line refusal."""
    shown = ", ".join(paths[:most])
    return shown + (f" and {len(paths) - most} more" if len(paths) > most else "")
