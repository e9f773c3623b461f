"""The ``.rrd`` files as this project writes them, and reading them back (CI checks, the
browser test, users' scripts).

Every series is a ``Scalars`` archetype on the duration timeline ``TIMELINE`` (integer
nanoseconds).  Rerun 0.41: ``rerun.chunk.RrdReader(path).stream()`` yields ``Chunk``
objects (``entity_path``, ``is_static``, ``to_record_batch()``); the record batch has a
``"sim_time"`` ``duration[ns]`` column and a ``"Scalars:scalars"`` ``list<double>`` column.
"""
from __future__ import annotations

import os
import pathlib
from typing import Any

import numpy as np
from rerun.chunk import RrdReader

__all__ = ["TIMELINE", "SCALARS_COMPONENT", "entity_paths", "read_scalars", "scalar_paths"]

TIMELINE = "sim_time"
"""Name of the Rerun duration timeline all data is logged on."""

SCALARS_COMPONENT = "Scalars:scalars"


def scalar_paths(path: str | os.PathLike) -> list[str]:
    """Sorted entity paths of the recording at ``path`` that hold a Scalars series."""
    out = set()
    for chunk in _chunks(path):
        if not chunk.is_static and SCALARS_COMPONENT in chunk.to_record_batch().schema.names:
            out.add(chunk.entity_path)
    return sorted(out)


def _chunks(path: str | os.PathLike) -> Any:
    """Iterate the chunks of the first recording store of ``path``."""
    p = pathlib.Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no recording at {p}")
    return RrdReader(p).stream()


def entity_paths(path: str | os.PathLike) -> list[str]:
    """Sorted entity paths present in the recording at ``path`` (excluding ``/__properties``)."""
    out = {c.entity_path for c in _chunks(path)}
    return sorted(e for e in out if not e.startswith("/__properties"))


def _normalize_entity(entity: str) -> str:
    return "/" + entity.strip("/")


def read_scalars(path: str | os.PathLike, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """Read back the ``Scalars`` series of ``entity`` from the ``.rrd`` at ``path``.

    Returns
    -------
    (t_ns, values):
        ``t_ns`` int64 nanoseconds on ``sim_time``, sorted ascending; ``values``
        float64 of shape ``(n,)``, or ``(n, k)`` if ``k > 1`` lines were logged.

    Raises
    ------
    KeyError
        If ``entity`` has no Scalars data; the message lists the available
        entity paths.
    """
    want = _normalize_entity(entity)
    ts: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    lens: list[np.ndarray] = []
    seen: set[str] = set()
    for chunk in _chunks(path):
        ep = chunk.entity_path
        seen.add(ep)
        if ep != want or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if SCALARS_COMPONENT not in names or TIMELINE not in names:
            continue
        tcol = rb.column(TIMELINE)
        ts.append(np.asarray(tcol.cast("int64").to_numpy(zero_copy_only=False), dtype=np.int64))
        scol = rb.column(SCALARS_COMPONENT)
        offsets = scol.offsets.to_numpy()
        lens.append(np.diff(offsets))
        flat = scol.values.to_numpy(zero_copy_only=False)
        vals.append(np.asarray(flat[offsets[0] : offsets[-1]], dtype=np.float64))
    if not ts:
        avail = sorted(e for e in seen if not e.startswith("/__properties"))
        raise KeyError(f"no Scalars for entity {want!r} in {path}; available entity paths: {avail}")
    t_ns = np.concatenate(ts)
    row_len = np.concatenate(lens)
    flat_v = np.concatenate(vals)
    k = int(row_len[0]) if row_len.size else 1
    if not np.all(row_len == k):
        raise ValueError(f"{want}: ragged Scalars rows (lengths {np.unique(row_len)})")
    v = flat_v.reshape(-1, k) if k != 1 else flat_v
    order = np.argsort(t_ns, kind="stable")
    return t_ns[order], v[order]
