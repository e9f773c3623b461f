"""``sea import LOG --format csv|mcap --map theta=...,tau=...``: a lab's own log as a dataset.

Reads a CSV file (a header row naming the columns) or a ROS 2 MCAP log, maps its
columns or topic fields onto the dataset's signals, and turns them into the dataset
contract (docs/design.md section 5) with the identification run's own filters
(``testbed.logs``: 1 kHz grid, Savitzky-Golay 0.101 s, 20 Hz windows).  Signals, SI:
``theta`` (rad, the load encoder), ``tau`` (N m, the spring-torque sensor), optional
``tau_ext`` (N m, a force sensor at the contact: gives labels) and, for CSV, ``t``
(s; default column ``t``).  Writes ``dataset.npz`` (or, with ``--gaps split``, one
``dataset-KK.npz`` per gap-free stretch) and ``summary.json`` (docs/cli.md section 8).
"""
from __future__ import annotations

import argparse
import csv
import math
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .common import UsageError, add_overwrite_argument, versions, write_json
from .outdir import StagedDir, check_target

if TYPE_CHECKING:  # numpy is imported once the log's header is read: a rejection stays light
    import numpy as np

__all__ = ["add_arguments", "parse_map", "read_csv", "read_mcap", "import_log"]

SIGNALS = ("t", "theta", "tau", "tau_ext")
_FIELD = re.compile(r"^(?P<topic>/[^:]+):(?P<path>[A-Za-z_][\w.]*(\[\d+\])?(\.[A-Za-z_]\w*(\[\d+\])?)*)$")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", type=Path, help="the log file: CSV with a header row, or ROS 2 MCAP")
    p.add_argument("--format", choices=("csv", "mcap"), default=None, help="csv or mcap (default: from the suffix)")
    p.add_argument("--map", required=True, dest="mapping",
                   help="signal=source,...: for CSV column names (theta=pos,tau=torque[,tau_ext=F][,t=time]); for "
                        "MCAP /topic:field (theta=/joint_states:position[0],tau=/sea/torque:data)")
    p.add_argument("--gaps", choices=("refuse", "split"), default="refuse",
                   help="a gap in the log: refuse it (default) or write one dataset per gap-free stretch")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    add_overwrite_argument(p)


def parse_map(text: str, fmt: str) -> dict[str, str]:
    """``theta=a,tau=b`` -> {signal: source}; refuses unknown or missing signals."""
    out = {}
    for item in (x.strip() for x in text.split(",") if x.strip()):
        key, sep, src = item.partition("=")
        key, src = key.strip(), src.strip()
        if not sep or not src or key not in SIGNALS:
            raise UsageError(f"--map: {item!r} is not SIGNAL=SOURCE with SIGNAL one of {', '.join(SIGNALS)}")
        if key in out:
            raise UsageError(f"--map: {key} given twice")
        if fmt == "mcap" and key != "t" and not _FIELD.match(src):
            raise UsageError(f"--map: {key}={src!r} is not /topic:field (e.g. /joint_states:position[0])")
        out[key] = src
    missing = [k for k in ("theta", "tau") if k not in out]
    if missing:
        raise UsageError(f"--map needs {' and '.join(missing)} (e.g. --map theta=pos,tau=torque)")
    if fmt == "mcap" and "t" in out:
        raise UsageError("--map: an MCAP log's time is each message's header stamp (or log time); drop t=")
    if fmt == "csv":
        out.setdefault("t", "t")
    return out


def read_csv(path: Path, mapping: dict[str, str]) -> dict:
    """{signal: LogChannel} from a CSV file with a header row; an empty cell is a missing sample."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:  # Excel's CSV starts with a BOM: dropped
            return _parse_csv(path, csv.reader(f), mapping)
    except UnicodeDecodeError as exc:
        raise UsageError(f"{str(path)!r} is not a UTF-8 text CSV (it holds the byte 0x{exc.object[exc.start]:02x}); "
                         "export the log as CSV, or pass --format mcap for an MCAP log") from None
    except csv.Error as exc:  # a NUL byte, an unterminated quote at the end
        raise UsageError(f"{str(path)!r} is not a readable CSV ({exc}); export the log as CSV") from None


def _parse_csv(path: Path, rows, mapping: dict[str, str]) -> dict:
    """{signal: LogChannel} of the rows of a CSV file (the header row first).  Refused, naming
    the line: a ragged row, a cell that is not a number, a value past its bound (docs/design.md
    section 5), a row out of time order.  An empty cell is a missing sample."""
    header = [h.strip() for h in next(rows, [])]
    absent = [c for c in mapping.values() if c not in header]
    if absent:
        raise UsageError(f"--map: no column {', '.join(map(repr, absent))} in {str(path)!r} "
                         f"(columns: {', '.join(header) or 'none'})")
    cols = {k: header.index(c) for k, c in mapping.items()}
    data, lines = {k: [] for k in cols}, []
    for line, row in enumerate(rows, start=2):
        if not row:  # a blank line (the one after the last row)
            continue
        if len(row) != len(header):
            raise UsageError(f"{str(path)!r} line {line} has {len(row)} cells but the header {len(header)}: "
                             "a ragged row; fix the log's rows")
        lines.append(line)
        for k, i in cols.items():
            cell = row[i].strip()
            try:
                data[k].append(float(cell) if cell else math.nan)
            except ValueError:
                raise UsageError(f"{str(path)!r} line {line}: column {mapping[k]!r} holds {cell!r}, "
                                 "not a number") from None
    import numpy as np

    data = {k: _checked(path, k, f"column {mapping[k]!r}", np.asarray(v), lambda i: f"line {lines[i]}")
            for k, v in data.items()}
    _in_time_order(path, data["t"], lines)
    from testbed.logs import LogChannel  # scipy's filters: imported once the file is known to be sound

    t = data.pop("t")
    return {k: LogChannel(k, t, v) for k, v in data.items()}


def _checked(path: Path, signal: str, source: str, values: np.ndarray, at) -> np.ndarray:
    """``values`` (NaN: a missing sample) when every present one is a finite number within the
    bound of ``signal`` (learning.dataset.real_array, the datasets' own check); UsageError naming
    the place ``at(i)`` of the first that is not."""
    import numpy as np

    from learning.dataset import BOUNDS, UNITS, DatasetError, real_array

    present = np.flatnonzero(~np.isnan(values))
    try:
        real_array(signal, values[present], BOUNDS.get(signal), UNITS.get(signal, ""),
                   label=f"{str(path)!r} {source} ({signal})", at=lambda i: at(int(present[i])),
                   fix="fix or drop those rows")
    except DatasetError as exc:
        raise UsageError(str(exc)) from None
    return values


def _in_time_order(path: Path, t: np.ndarray, lines: list[int]) -> None:
    """Refuse rows out of time order (sorting them would hide a broken log) and repeated stamps."""
    import numpy as np

    present = np.flatnonzero(~np.isnan(t))
    back = np.flatnonzero(np.diff(t[present]) <= 0)
    if back.size:
        i, j = present[back[0]], present[back[0] + 1]
        what = "repeats the time stamp of" if t[j] == t[i] else "is earlier than"
        raise UsageError(f"{str(path)!r} line {lines[j]}: t = {float(t[j])!r} s {what} line {lines[i]} "
                         f"({float(t[i])!r} s): rows must be in time order; sort the log by time and drop duplicates")


def _field(msg, path: str) -> float:
    for part in path.split("."):
        m = re.fullmatch(r"(\w+)(?:\[(\d+)\])?", part)
        msg = getattr(msg, m.group(1))
        if m.group(2) is not None:
            msg = msg[int(m.group(2))]
    return float(msg)


def read_mcap(path: Path, mapping: dict[str, str]) -> tuple[dict, int]:
    """{signal: LogChannel} from a ROS 2 MCAP log, and the first stamp (ns) the times count
    from.  Time: the message's ``header.stamp`` when it has a header, else its log time."""
    try:
        from mcap_ros2.reader import read_ros2_messages
    except ImportError:
        raise UsageError("--format mcap needs the [mcap] extra: pip install 'sea-testbed[mcap]'") from None
    import numpy as np

    from testbed.logs import LogChannel

    want = {k: _FIELD.match(src).groupdict() for k, src in mapping.items()}
    series = {k: ([], []) for k in want}
    topics = sorted({w["topic"] for w in want.values()})
    try:
        for m in read_ros2_messages(str(path), topics=topics):
            h = getattr(m.ros_msg, "header", None)
            stamp = h.stamp.sec * 10**9 + h.stamp.nanosec if h is not None else m.log_time_ns
            for k, w in want.items():
                if w["topic"] == m.channel.topic:
                    try:
                        value = _field(m.ros_msg, w["path"])
                    except (AttributeError, IndexError, TypeError, ValueError):
                        raise UsageError(f"--map: {k}={mapping[k]!r}: no number at {w['path']!r} in the "
                                         f"{m.schema.name} messages of {w['topic']}") from None
                    series[k][0].append(stamp)
                    series[k][1].append(value)
    except UsageError:
        raise
    except Exception as exc:  # noqa: BLE001 - a broken file, in one line
        raise UsageError(f"{str(path)!r} is not a readable ROS 2 MCAP log: {type(exc).__name__}: {exc}") from None
    empty = [f"{k} ({mapping[k]})" for k, (t, _) in series.items() if not t]
    if empty:
        raise UsageError(f"--map: no messages for {', '.join(empty)} in {str(path)!r}")
    for k, (_, x) in series.items():
        _checked(path, k, f"field {mapping[k]!r}", np.asarray(x, dtype=float), lambda i: f"message {i}")
    t0 = min(t[0] for t, _ in series.values())
    return {k: LogChannel(k, (np.asarray(t, dtype=np.int64) - t0) * 1e-9, np.asarray(x))
            for k, (t, x) in series.items()}, t0


def _load(log: Path, fmt: str, mapping: dict[str, str]):
    try:
        if fmt == "csv":
            return read_csv(log, mapping), None
        return read_mcap(log, mapping)
    except ValueError as exc:  # testbed.logs.LogError: imported only once the rows were read
        logs = sys.modules.get("testbed.logs")
        if logs is not None and isinstance(exc, logs.LogError):
            raise UsageError(f"{str(log)!r}: {exc}") from None
        raise


def import_log(log: Path, out: Path, mapping_text: str, *, fmt: str | None = None, gaps: str = "refuse",
               overwrite: bool = False) -> dict:
    """Read, resample, write (staged: all files or none); returns the summary."""
    fmt = fmt or {".csv": "csv", ".mcap": "mcap"}.get(log.suffix.lower())
    if fmt is None:
        raise UsageError(f"--format: cannot tell csv or mcap from {log.name!r}; pass --format")
    mapping = parse_map(mapping_text, fmt)
    if not log.is_file():
        raise UsageError(f"no log file at {str(log)!r}")
    check_target(Path(out).absolute(), overwrite)
    channels, t0 = _load(log, fmt, mapping)  # read and checked before the filters (scipy) are imported
    from learning import Dataset, save_dataset
    from testbed.logs import LogError, resample_log

    try:
        parts, report = resample_log(channels)
    except LogError as exc:
        raise UsageError(f"{str(log)!r}: {exc}") from None
    if report["gaps_s"] and gaps == "refuse":
        shown = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in report["gaps_s"][:3])
        raise UsageError(f"{str(log)!r} has {len(report['gaps_s'])} gaps ({shown}{', ...' if len(report['gaps_s']) > 3 else ''});"
                         " pass --gaps split for one dataset per gap-free stretch")
    names = ["dataset.npz"] if len(parts) == 1 and gaps == "refuse" else [f"dataset-{k:02d}.npz" for k in range(len(parts))]
    summary = dict(command="sea import", log=str(log), format=fmt, map=mapping, start_stamp_ns=t0, files=names,
                   samples=[len(p.t) for p in parts], **report, versions=versions())
    with StagedDir(out, overwrite=overwrite, what="sea import") as staged:
        for name, p in zip(names, parts):
            meta = dict(p.meta, source="sea import", log=log.name, format=fmt, map=mapping, start_stamp_ns=t0)
            save_dataset(staged / name, Dataset(meta=meta, **p.arrays()))
        write_json(staged / "summary.json", summary)
    return summary
