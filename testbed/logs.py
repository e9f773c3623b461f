"""A real rig's log, at any rate and with gaps, to the identification samples.

The same pipeline as the simulator's identification run (``identification.downsample``):
each channel is interpolated linearly onto a 1 kHz grid (the rig's control rate), then
the same Savitzky-Golay filters (cubic, 0.101 s) give theta, theta_dot, theta_ddot and
tau, and the same 20 Hz windows give the samples, tau_ext and labels.  A 1 kHz log on
the grid is therefore turned into exactly what ``identify`` makes of it; a slower or
jittered log into its linear interpolation's samples (docs/cli.md section 8).

Gaps: a step longer than :data:`GAP_FACTOR` times a channel's median step (or
:data:`GAP_MIN_S`) in any channel.  The grid never bridges one: the log is split into
the gap-free intervals that all channels cover, and intervals shorter than
:data:`MIN_SEGMENT_S` are dropped.  The caller refuses or splits (``sea import --gaps``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the filters (scipy) are imported by resample_log: reading a log stays light
    from .identification import IdentificationSamples, LabelThresholds

__all__ = ["LogError", "LogChannel", "Segment", "GAP_FACTOR", "GAP_MIN_S", "MIN_RATE_HZ", "MIN_SEGMENT_S",
           "GRID_DT", "segments", "resample_log"]

#: s: the grid the filters run on (the rig's 1 kHz control rate).
GRID_DT = 1e-3
#: A step longer than this many median steps of its channel is a gap...
GAP_FACTOR = 3.0
#: ... and never one shorter than this (s): a 20 Hz channel's 50 ms steps are not gaps.
GAP_MIN_S = 0.01
#: Hz: the slowest channel accepted (the 0.101 s filter then spans at least 10 samples).
MIN_RATE_HZ = 100.0
#: s: the shortest gap-free interval kept (44 samples at 20 Hz: what classify needs).
MIN_SEGMENT_S = 2.2
CHANNELS = ("theta", "tau", "tau_ext")


class LogError(ValueError):
    """A log that cannot be turned into a dataset (the message says why)."""


@dataclass(frozen=True)
class LogChannel:
    """One signal of a log: sample times (s) and values (SI: rad, N m)."""

    name: str
    t: np.ndarray
    x: np.ndarray

    def __post_init__(self):
        t, x = np.asarray(self.t, dtype=float), np.asarray(self.x, dtype=float)
        keep = np.isfinite(t) & np.isfinite(x)  # an empty cell is a missing sample, not a value
        t, x = t[keep], x[keep]
        if t.size < 2:
            raise LogError(f"channel {self.name!r} has {t.size} usable samples")
        back = np.flatnonzero(np.diff(t) <= 0)
        if back.size:  # refused, not sorted: a log out of time order is a broken log
            i = int(back[0])
            raise LogError(f"channel {self.name!r}: sample {i + 1} (t = {float(t[i + 1])!r} s) is not after sample {i} "
                           f"(t = {float(t[i])!r} s); the samples must be in time order without repeated stamps")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "x", x)

    @property
    def median_step(self) -> float:
        return float(np.median(np.diff(self.t)))

    def gaps(self) -> list[tuple[float, float]]:
        """(start, stop) of every step longer than the gap threshold, s."""
        d = np.diff(self.t)
        limit = max(GAP_FACTOR * self.median_step, GAP_MIN_S)
        return [(float(self.t[i]), float(self.t[i + 1])) for i in np.flatnonzero(d > limit)]


@dataclass(frozen=True)
class Segment:
    """A gap-free interval every channel covers, s."""

    start: float
    stop: float

    @property
    def duration(self) -> float:
        return self.stop - self.start


def segments(channels: dict[str, LogChannel]) -> tuple[list[Segment], list[tuple[float, float]], list[Segment]]:
    """(kept segments, the gaps, dropped short segments) of the channels' common cover."""
    lo = max(c.t[0] for c in channels.values())
    hi = min(c.t[-1] for c in channels.values())
    gaps = sorted({g for c in channels.values() for g in c.gaps() if g[1] > lo and g[0] < hi})
    cuts, start = [], lo
    for a, b in gaps:
        if a > start:
            cuts.append(Segment(start, a))
        start = max(start, b)
    if hi > start:
        cuts.append(Segment(start, hi))
    kept = [s for s in cuts if s.duration >= MIN_SEGMENT_S]
    return kept, gaps, [s for s in cuts if s.duration < MIN_SEGMENT_S]


def _check_rates(channels: dict[str, LogChannel]) -> None:
    for c in channels.values():
        if 1.0 / c.median_step < MIN_RATE_HZ * (1 - 1e-6):
            raise LogError(f"channel {c.name!r} is sampled at {1 / c.median_step:.4g} Hz; the identification "
                           f"filters (0.101 s) need at least {MIN_RATE_HZ:g} Hz")


def resample_log(channels: dict[str, LogChannel], *, rate_hz: float = 20.0,
                 thresholds: LabelThresholds | None = None) -> tuple[list[IdentificationSamples], dict]:
    """The 20 Hz samples of every kept segment, and a report (gaps, segments, rates).

    ``channels`` needs ``theta`` and ``tau``; ``tau_ext`` (a force sensor) is optional and
    gives ``tau_ext`` and the labels; ``thresholds`` default to identify's.
    """
    from .identification import LabelThresholds, samples_from_signals

    thresholds = LabelThresholds() if thresholds is None else thresholds
    missing = [n for n in ("theta", "tau") if n not in channels]
    if missing:
        raise LogError(f"the log needs {' and '.join(missing)}")
    _check_rates(channels)
    kept, gaps, dropped = segments(channels)
    if not kept:
        raise LogError(f"no gap-free stretch of at least {MIN_SEGMENT_S} s covered by every channel "
                       f"({len(gaps)} gaps)")
    out = []
    for seg in kept:
        # the grid: multiples of GRID_DT from the segment's start (a 1 kHz log's own instants)
        n = int(np.floor(seg.duration / GRID_DT + 1e-9)) + 1
        grid = seg.start + GRID_DT * np.arange(n)
        own = channels["theta"].t[(channels["theta"].t >= seg.start - 1e-9) & (channels["theta"].t <= grid[-1] + 1e-9)]
        if own.size == n and np.max(np.abs(own - grid)) < 1e-9:
            grid = own  # a log on the grid keeps its own time stamps (bit for bit what identify makes)
        sig = {k: np.interp(grid, c.t, c.x) for k, c in channels.items()}
        out.append(samples_from_signals(grid, sig["theta"], sig["tau"], sig.get("tau_ext"), GRID_DT,
                                        rate_hz=rate_hz, thresholds=thresholds))
    report = dict(rates_hz={k: 1.0 / c.median_step for k, c in channels.items()},
                  gaps_s=[list(g) for g in gaps], segments_s=[[s.start, s.stop] for s in kept],
                  dropped_short_segments_s=[[s.start, s.stop] for s in dropped],
                  grid_hz=1.0 / GRID_DT, gap_rule=f"a step > max({GAP_FACTOR:g} x the channel's median step, "
                                                  f"{GAP_MIN_S:g} s)")
    return out, report
