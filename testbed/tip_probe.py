"""A probe pinned to the tip's contact pad of an n-joint rig, driven through points of the arm's plane.

The 1-DOF probe (:class:`testbed.perturbation.ProbeDrive`) is driven by an angle along the
actuator's circle; an arm's tip moves in the plane, so :class:`TipProbe` is driven by a
world point (x, z) per control step.  The loop moves the scene's mocap ``probe`` there
(y: the pad's, the arm's plane) and couples it to the pad with ``probe_coupling`` (a
stiff connect, 0.005 s), as for the actuator; the interaction is what the contact-site
sensor reads (``Trajectory.tau_ext`` = J(q)^T f per joint).  docs/arm.md section 9.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .perturbation import ProbeDrive

__all__ = ["TipProbe"]


@dataclass(frozen=True)
class TipProbe:
    """``position`` (N, 2): the probe's (x, z) world point per control step, m;
    ``cruise`` (N,): True on the constant-speed stretches of :meth:`through`."""

    position: np.ndarray = field(repr=False)
    cruise: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self):
        p = np.array(self.position, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 1 or not np.all(np.isfinite(p)):
            raise ValueError(f"a tip probe needs a finite (N, 2) array of (x, z) points in m, got shape {p.shape}")
        p.flags.writeable = False
        object.__setattr__(self, "position", p)
        if self.cruise is not None:
            c = np.array(self.cruise, dtype=bool)
            if c.shape != (len(p),):
                raise ValueError("a tip probe's cruise mask needs one entry per step")
            c.flags.writeable = False
            object.__setattr__(self, "cruise", c)

    def __len__(self) -> int:
        return len(self.position)

    @classmethod
    def through(cls, points, speed: float, dt: float, *, ramp: float = 0.2, dwell: float = 0.3) -> "TipProbe":
        """Straight legs through ``points`` ((x, z) m, at least two) at ``speed`` m/s with
        the 1-DOF sweep's trapezoidal profile (:meth:`ProbeDrive.sweep`: ``ramp`` s to
        cruise, ``dwell`` s at rest before the first leg and at every point)."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError(f"a tip probe path needs at least two (x, z) points in m, got shape {pts.shape}")
        pos, cruise = [], []
        for k, (a, b) in enumerate(zip(pts[:-1], pts[1:])):
            length = float(np.hypot(*(b - a)))
            if not length > 0:
                raise ValueError(f"tip probe points {k} and {k + 1} coincide: a leg needs a length")
            leg = ProbeDrive.sweep((0.0, length), speed, dt, ramp=ramp, dwell=dwell)
            skip = 0 if k == 0 else int(round(dwell / dt))  # one dwell between legs, not two
            s = leg.theta[skip:] / length
            pos.append(a + s[:, None] * (b - a))
            cruise.append(leg.cruise[skip:])
        return cls(np.concatenate(pos), np.concatenate(cruise))
