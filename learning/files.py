"""Atomic file output: the one writer every result file goes through.

A file is written to a temporary name in its destination directory and renamed over
the destination only when complete, so an interrupted or failed write leaves the old
file or none, never half of one.  The result gets the permissions of a normally
created file (``mkstemp`` makes 0600; results are for others to read).  An ``OSError`` (a full
disk, an I/O error) propagates with the destination as its ``filename``.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable

__all__ = ["atomic_write"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp_path)`` on a temporary file beside ``path``, then rename it over
    ``path``; the temporary file is removed on any failure.  Returns ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename in (tmp, None):
            exc.filename = str(path)  # name the file the caller asked for, not the temporary one
        raise
    return path
