"""Rerun recording helpers for the scenarios (presentation only).

This module only *presents* results that were computed elsewhere: it writes
time series and a 3D view of the series-elastic actuator into a Rerun
``.rrd`` file, with the default viewer layout of ``scenarios.report.blueprint``; reading
the files back is ``scenarios.report.rrd_format``.  It performs no numerics beyond converting times to
integer nanoseconds and decimating arrays for the 3D view.

Conventions
-----------
* Time is logged on the duration timeline ``"sim_time"``; input times are in
  seconds (float) and are converted exactly once with
  ``np.round(t * 1e9).astype(np.int64)`` so that every series logged from the
  same time array joins exactly on the same integer nanoseconds.
* Angles are in radians, lengths in metres, torques in N·m (the caller's units
  are passed through unchanged).
* World frame: right-handed, z up.  The hinge axis is world ``-y`` through the
  origin; a link angle ``theta`` puts the link tip at
  ``(L sin theta, 0, -L cos theta)`` (``theta = 0`` hangs straight down).

Rerun 0.41 notes (checked against the installed SDK)
---------------------------------------------------
* ``rr.TimeColumn(..., duration=float_array)`` *truncates* ``t * 1e9``; an
  ``int64`` array would also be multiplied by 1e9.  We therefore always pass a
  ``timedelta64[ns]`` array, which is taken as-is.
* A fresh ``rr.RecordingStream`` buffers everything in memory until a sink is
  set; ``RecordingStream.binary_stream()`` takes the buffer, so the layout can be
  decided at save time.  We do not use ``RecordingStream.save``: on a full disk its
  file sink logs the error and its flush then never returns, not even on SIGINT.
"""

from __future__ import annotations

import math
import os
import pathlib
import uuid
from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr

from learning.files import atomic_write

from .blueprint import default_blueprint
from .rrd_format import TIMELINE

__all__ = [
    "FLUSH_TIMEOUT_S",
    "Recording",
    "decimation_indices",
    "to_ns",
]

#: Namespace of the recording ids derived from a run's key (uuid5).
_ID_NAMESPACE = uuid.UUID("6b1f3c2e-9d3a-5e0f-8a57-5ea7e57bed00")

#: s: the longest wait for Rerun to encode a recording into memory (a quick run takes < 0.1 s).
FLUSH_TIMEOUT_S = 60.0


# Geometry of the drawing (metres).
_ROTOR_RADIUS = 0.04
_ROTOR_Y = 0.05
_MALLET_RADIUS = 0.015
_PROBE_RADIUS = 0.008
_AXIS_HALF_LENGTH = 0.08


def to_ns(t: np.ndarray) -> np.ndarray:
    """Convert times in seconds (float array) to integer nanoseconds (int64)."""
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def _time_column(t_ns: np.ndarray) -> rr.TimeColumn:
    """Build a ``sim_time`` column from int64 nanoseconds (exact, no rescaling)."""
    return rr.TimeColumn(TIMELINE, duration=np.asarray(t_ns, dtype=np.int64).astype("timedelta64[ns]"))


def decimation_indices(t: np.ndarray, max_rate_hz: float) -> np.ndarray:
    """Indices of a uniform-stride subset of ``t`` (seconds) with rate <= ``max_rate_hz`` (Hz).

    The stride is chosen from the median sample period, so for uniformly
    sampled data consecutive kept samples are at least ``1 / max_rate_hz``
    seconds apart.  The first sample is always kept.
    """
    t = np.asarray(t, dtype=np.float64)
    n = t.shape[0]
    if n <= 1 or not np.isfinite(max_rate_hz) or max_rate_hz <= 0:
        return np.arange(n)
    dt = float(np.median(np.diff(t)))
    if dt <= 0:
        return np.arange(n)
    stride = max(1, math.ceil(1.0 / (max_rate_hz * dt) - 1e-6))
    return np.arange(0, n, stride)


def _quat_about_minus_y(angle: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) of a rotation by ``angle`` (rad) about world -y."""
    half = 0.5 * np.asarray(angle, dtype=np.float64)
    q = np.zeros((half.shape[0], 4), dtype=np.float64)
    q[:, 1] = -np.sin(half)
    q[:, 3] = np.cos(half)
    return q


def _circle_xz(radius: float, n: int = 48) -> np.ndarray:
    """Closed polyline of a circle of ``radius`` (m) in the local x-z plane."""
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return np.stack([radius * np.sin(a), np.zeros_like(a), -radius * np.cos(a)], axis=1)


class Recording:
    """A Rerun recording of one scenario run, written to a single ``.rrd`` file.

    Wraps a dedicated :class:`rerun.RecordingStream` (not the global one), so
    several recordings can be written in one process.  Data is buffered in
    memory until :meth:`save`.  Can be used as a context manager (the stream is
    disconnected on exit; nothing is written unless :meth:`save` was called).
    """

    def __init__(self, application_id: str, recording_name: str | None = None, key: str | None = None) -> None:
        self.application_id = application_id
        self.recording_name = recording_name
        # the same run (application and key, e.g. its seed) gets the same recording id;
        # Rerun's blueprint ids and the start-time property stay its own, so two such files
        # match by `rerun rrd compare`, not byte for byte
        recording_id = uuid.uuid4() if key is None else uuid.uuid5(_ID_NAMESPACE, f"{application_id}:{key}")
        self.recording_id = str(recording_id)
        self._rec = rr.RecordingStream(
            application_id=application_id,
            recording_id=recording_id,
            send_properties=True,
        )
        if recording_name is not None:
            self._rec.send_recording_name(recording_name)
        self._scalar_paths: list[str] = []
        self._has_world = False
        self._text_paths: list[str] = []
        self._saved: pathlib.Path | None = None
        self._encoded: bytes | None = None

    # -- context manager -------------------------------------------------
    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Disconnect the underlying stream (drops unsaved data)."""
        try:
            self._rec.disconnect()
        except Exception:  # pragma: no cover - best effort on teardown
            pass

    @property
    def stream(self) -> rr.RecordingStream:
        """The underlying :class:`rerun.RecordingStream` (for custom logging)."""
        return self._rec

    @property
    def scalar_paths(self) -> list[str]:
        """Entity paths logged with :meth:`scalars`, in first-logged order."""
        return list(self._scalar_paths)

    def _check_open(self) -> None:
        if self._saved is not None:
            raise RuntimeError(f"Recording already saved to {self._saved}; create a new Recording")
        if self._encoded is not None:
            raise RuntimeError("Recording already encoded by save(); create a new Recording")

    # -- time series -----------------------------------------------------
    def scalars(
        self,
        path: str,
        t: np.ndarray,
        values: np.ndarray,
        *,
        name: str | Sequence[str] | None = None,
        color: Any = None,
    ) -> None:
        """Log a scalar time series (or several lines) under entity ``path``.

        Parameters
        ----------
        path:
            Entity path, e.g. ``"/theta"`` or ``"/passivity/gp/energy"``.
        t:
            Sample times in seconds, shape ``(n,)``; converted to int ns exactly.
        values:
            Values in the caller's units, shape ``(n,)`` or ``(n, k)`` for ``k``
            lines under one entity.
        name:
            Legend name (``str``) or one name per line (sequence of ``k``).
            Defaults to the last path segment (suffixed ``[i]`` for ``k > 1``).
        color:
            One RGB(A) colour, or ``k`` colours for ``k`` lines; ``None`` lets the
            viewer choose.
        """
        self._check_open()
        t_ns = to_ns(t)
        v = np.asarray(values, dtype=np.float64)
        if v.ndim not in (1, 2) or v.shape[0] != t_ns.shape[0]:
            raise ValueError(
                f"scalars({path!r}): values shape {v.shape} incompatible with t shape {t_ns.shape}; "
                "expected (n,) or (n, k)"
            )
        k = 1 if v.ndim == 1 else v.shape[1]
        leaf = path.rstrip("/").rsplit("/", 1)[-1] or path
        if name is None:
            names: list[str] = [leaf] if k == 1 else [f"{leaf}[{i}]" for i in range(k)]
        elif isinstance(name, str):
            names = [name] if k == 1 else [f"{name}[{i}]" for i in range(k)]
        else:
            names = [str(s) for s in name]
            if len(names) != k:
                raise ValueError(f"scalars({path!r}): {len(names)} names for {k} lines")
        style: dict[str, Any] = {"names": names}
        if color is not None:
            c = np.asarray(color)
            if c.ndim == 1:
                c = np.tile(c, (k, 1))
            style["colors"] = c
        self._rec.log(path, rr.SeriesLines(**style), static=True)
        self._rec.send_columns(
            path,
            indexes=[_time_column(t_ns)],
            columns=rr.Scalars.columns(scalars=v),
        )
        if path not in self._scalar_paths:
            self._scalar_paths.append(path)

    # -- 3D view ---------------------------------------------------------
    def actuator_world(
        self,
        t: np.ndarray,
        theta: np.ndarray,
        theta_motor: np.ndarray,
        *,
        mallet_pos: np.ndarray | None = None,
        probe_pos: np.ndarray | None = None,
        link_length: float = 0.15,
        contact_radius: float = 0.12,
        max_rate_hz: float = 60.0,
    ) -> None:
        """Log an animated 3D view of the actuator under ``/world``.

        t : sample times (s), shape (n,); theta : load-link angle (rad; 0 hanging down,
        positive swings the tip towards +x, about world -y); theta_motor : rotor angle
        (rad), same convention (its indicator against the link shows the spring
        deflection); mallet_pos, probe_pos : world positions (m), shape (n, 3), NaN
        rows hide them; link_length, contact_radius : m; max_rate_hz : the largest
        frame rate of the 3D entities (arrays are decimated).

        Entities: ``/world`` (view coordinates), ``/world/base``,
        ``/world/axis`` (static), ``/world/link`` (animated transform) with
        ``/world/link/bar`` and ``/world/link/contact_site``, ``/world/rotor``
        (animated transform) with ``/world/rotor/ring`` and
        ``/world/rotor/indicator``, ``/world/mallet``, ``/world/probe``.
        """
        self._check_open()
        rec = self._rec
        t, theta, theta_motor = (np.asarray(a, dtype=np.float64) for a in (t, theta, theta_motor))
        n = t.shape[0]
        if theta.shape != (n,) or theta_motor.shape != (n,):
            raise ValueError("actuator_world: t, theta, theta_motor must all have shape (n,)")
        idx = decimation_indices(t, max_rate_hz)
        t_ns = to_ns(t[idx])
        m = idx.shape[0]

        self._static_bench(float(link_length), float(contact_radius))
        rec.send_columns(
            "/world/link",
            indexes=[_time_column(t_ns)],
            columns=rr.Transform3D.columns(quaternion=_quat_about_minus_y(theta[idx])),
        )
        rec.send_columns(
            "/world/rotor",
            indexes=[_time_column(t_ns)],
            columns=rr.Transform3D.columns(
                translation=np.tile([0.0, _ROTOR_Y, 0.0], (m, 1)),
                quaternion=_quat_about_minus_y(theta_motor[idx]),
            ),
        )

        if mallet_pos is not None:
            self._moving_sphere("/world/mallet", t_ns, mallet_pos, idx, n, _MALLET_RADIUS, (150, 90, 60))
        if probe_pos is not None:
            self._moving_sphere("/world/probe", t_ns, probe_pos, idx, n, _PROBE_RADIUS, (80, 220, 120))
        self._has_world = True

    def chain_world(self, t: np.ndarray, points: np.ndarray, *, max_rate_hz: float = 30.0) -> None:
        """Log an animated 3D view of a planar chain under ``/world/chain``: ``points``
        (n, k, 3) m are the joint axes' and the tip's world positions at times ``t`` (s),
        drawn as one line strip through them and their points (decimated to ``max_rate_hz``)."""
        self._check_open()
        t, points = np.asarray(t, dtype=np.float64), np.asarray(points, dtype=np.float64)
        if points.ndim != 3 or points.shape[0] != t.shape[0] or points.shape[2] != 3:
            raise ValueError("chain_world: points must have shape (n, k, 3) for t of shape (n,)")
        rec = self._rec
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for i in decimation_indices(t, max_rate_hz):
            rec.set_time(TIMELINE, duration=float(t[i]))
            rec.log("/world/chain/links", rr.LineStrips3D([points[i]], radii=0.006, colors=[(90, 120, 200)]))
            rec.log("/world/chain/joints", rr.Points3D(points[i], radii=0.012, colors=[(230, 150, 40)]))
        self._has_world = True

    def _static_bench(self, L: float, contact_radius: float) -> None:
        """The parts of /world that do not move: base, axis, and the link's and rotor's
        geometry in their own frames (the transforms animate them)."""
        rec = self._rec
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(
            "/world/base",
            rr.Boxes3D(
                centers=[[0.0, -0.03, 0.06], [0.0, -0.03, -(L + 0.05)]],
                half_sizes=[[0.03, 0.01, 0.08], [0.12, 0.04, 0.005]],
                colors=[[110, 110, 120], [80, 80, 90]],
                fill_mode="solid",
            ),
            static=True,
        )
        rec.log(
            "/world/axis",
            rr.LineStrips3D(
                [[[0.0, -_AXIS_HALF_LENGTH, 0.0], [0.0, _AXIS_HALF_LENGTH, 0.0]]],
                radii=0.004,
                colors=[[200, 200, 200]],
                labels=["hinge axis (-y)"],
            ),
            static=True,
        )
        # load link: rotates about -y; rotor: a ring at y = +0.05 with an indicator line
        rec.log("/world/link/bar",
                rr.LineStrips3D([[[0.0, 0.0, 0.0], [0.0, 0.0, -L]]], radii=0.006, colors=[[230, 150, 40]]),
                static=True)
        rec.log("/world/link/contact_site",
                rr.Points3D([[0.0, 0.0, -contact_radius]], radii=0.007, colors=[[240, 60, 60]]), static=True)
        rec.log("/world/rotor/ring",
                rr.LineStrips3D([_circle_xz(_ROTOR_RADIUS)], radii=0.003, colors=[[70, 130, 220]]), static=True)
        rec.log("/world/rotor/indicator",
                rr.LineStrips3D([[[0.0, 0.0, 0.0], [0.0, 0.0, -_ROTOR_RADIUS]]], radii=0.004,
                                colors=[[40, 220, 255]]), static=True)

    def _moving_sphere(
        self,
        path: str,
        t_ns: np.ndarray,
        pos: np.ndarray,
        idx: np.ndarray,
        n: int,
        radius: float,
        color: tuple[int, int, int],
    ) -> None:
        """Log a sphere of ``radius`` (m) following ``pos[idx]`` (m); NaN rows -> hidden."""
        p = np.asarray(pos, dtype=np.float64)
        if p.shape != (n, 3):
            raise ValueError(f"{path}: position array must have shape ({n}, 3), got {p.shape}")
        p = p[idx]
        visible = np.all(np.isfinite(p), axis=1)
        self._rec.log(path, rr.Points3D.from_fields(radii=[radius], colors=[color]), static=True)
        cols = rr.Points3D.columns(positions=p[visible].reshape(-1, 3)).partition(visible.astype(np.int64))
        self._rec.send_columns(path, indexes=[_time_column(t_ns)], columns=cols)

    # -- text --------------------------------------------------------------
    def text(self, path: str, markdown: str) -> None:
        """Log a static markdown :class:`rerun.TextDocument` at ``path`` (e.g. a summary)."""
        self._check_open()
        self._rec.log(path, rr.TextDocument(markdown, media_type=rr.MediaType.MARKDOWN), static=True)
        if path not in self._text_paths:
            self._text_paths.append(path)

    # -- output ------------------------------------------------------------
    def save(self, path: str | os.PathLike, blueprint: Any = None) -> pathlib.Path:
        """Write the recording to ``path`` atomically and return the resolved path.

        The recording is encoded into memory (``RecordingStream.binary_stream``, the
        flush bounded by :data:`FLUSH_TIMEOUT_S`) and the bytes are written by
        :func:`learning.files.atomic_write`, so a full disk or an I/O error is an
        ``OSError`` here, in seconds: Rerun's own file sink logs such an error and then
        blocks forever in its flush (issue 11).  If ``blueprint`` is ``None``,
        :func:`default_blueprint` of the logged scalar paths is embedded as the
        application's default blueprint.  No viewer is spawned.  A recording can be
        saved once.

        Raises
        ------
        OSError
            If the file cannot be written (no temporary file is left behind).
        """
        if self._saved is not None:
            raise RuntimeError(f"Recording already saved to {self._saved}; create a new Recording")
        dest = pathlib.Path(path).expanduser().resolve()
        data = self._encode(blueprint)

        def write(tmp: str) -> None:
            with open(tmp, "wb") as f:
                f.write(data)

        try:
            atomic_write(dest, write)
        except OSError as exc:
            raise type(exc)(exc.errno, f"cannot write recording: {exc.strerror or exc}", str(dest)) from exc
        self._saved = dest
        return dest

    def _encode(self, blueprint: Any) -> bytes:
        """The .rrd bytes, encoded once (a failed write can be retried with the same bytes)."""
        if self._encoded is None:
            if blueprint is None:
                blueprint = default_blueprint(
                    self._scalar_paths, has_world=self._has_world, text_paths=self._text_paths
                )
            stream = self._rec.binary_stream()
            self._rec.send_blueprint(blueprint, make_active=True, make_default=True)
            try:
                data = stream.read(flush=True, flush_timeout_sec=FLUSH_TIMEOUT_S)
            finally:
                self._rec.disconnect()
            if not data:
                raise OSError("rerun encoded an empty recording")
            self._encoded = data
        return self._encoded


# ---------------------------------------------------------------------------
# Blueprint
# ---------------------------------------------------------------------------
