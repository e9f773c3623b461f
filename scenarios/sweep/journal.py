"""A sweep's journal: one JSON line per finished task, appended and flushed, so that an
interrupted sweep resumes where it stopped."""
from __future__ import annotations

import errno
import json
import os
from pathlib import Path

__all__ = ["read_journal", "append_journal"]


def read_journal(path: Path) -> dict[str, dict]:
    """key -> row of a journal file (JSON lines); a torn last line (an interrupted
    write) is ignored."""
    rows = {}
    if not Path(path).is_file():
        return rows
    for line in Path(path).read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "key" in row:
            rows[row["key"]] = row
    return rows


def append_journal(path: Path, row: dict) -> None:
    """Append one row as one write of one line, flushed to disk (O_APPEND); after a
    torn last line (an interrupted write) the row starts on a new line."""
    data = (json.dumps(row, sort_keys=True, allow_nan=False) + "\n").encode()
    try:
        fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            size = os.fstat(fd).st_size
            if size and os.pread(fd, 1, size - 1) != b"\n":
                data = b"\n" + data
            if os.write(fd, data) != len(data):  # a short write: the disk filled up on this line
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:  # named, for the one-line message
        raise OSError(exc.errno, exc.strerror, str(path)) from None
