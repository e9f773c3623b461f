"""Forward kinematics and Jacobian of a planar serial chain's tip (issue 21, item 4).

The arm moves in a vertical plane; points are (x, z) in m, angles relative (each joint's
angle adds to the one before), a positive angle turning (x, z) by
R(a) = [[cos a, -sin a], [sin a, cos a]]; q = 0 is the pose the link offsets are given in
(for models/arm2.xml: hanging, docs/arm.md section 1).  The numbers come from the model
(the scenario reads them); the controllers never read MuJoCo.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import GainError

__all__ = ["PlanarChain"]


@dataclass(frozen=True)
class PlanarChain:
    """Joint k's next joint (or the tip, for the last) at ``offsets[k]`` (x, z) m in link
    k's frame; the first joint at the origin."""

    offsets: tuple  # ((x, z) m per link)

    def __post_init__(self):
        off = np.asarray(self.offsets, dtype=float)
        if off.ndim != 2 or off.shape[1] != 2 or len(off) < 1 or not np.isfinite(off).all():
            raise GainError(f"offsets must be one finite (x, z) pair in m per link, got {self.offsets!r}")
        object.__setattr__(self, "offsets", tuple(tuple(float(v) for v in row) for row in off))

    @property
    def n_joints(self) -> int:
        return len(self.offsets)

    def _segments(self, q) -> tuple[list, list]:
        """Each link's vector R(q_1 + ... + q_k) offset_k, its x and z components, m.  Plain
        floats: a controller calls this every step, and for a few links numpy's per-call
        overhead is most of the cost (benchmarks/bench_rig.py)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise GainError(f"need {self.n_joints} joint angles (rad), got shape {q.shape}")
        xs, zs, a = [], [], 0.0
        for qk, (ox, oz) in zip(q.tolist(), self.offsets):
            a += qk
            c, s = math.cos(a), math.sin(a)
            xs.append(c * ox - s * oz)
            zs.append(s * ox + c * oz)
        return xs, zs

    def tip(self, q) -> np.ndarray:
        """(x, z) of the tip, m, at joint angles q (rad)."""
        xs, zs = self._segments(q)
        return np.array([sum(xs), sum(zs)])

    def points(self, q) -> np.ndarray:
        """(n + 1, 2) (x, z) m: the first joint (the origin), each next joint, the tip."""
        xs, zs = self._segments(q)
        return np.vstack([np.zeros(2), np.column_stack([np.cumsum(xs), np.cumsum(zs)])])

    def jacobian(self, q) -> np.ndarray:
        """d tip / dq, (2, n) m/rad: joint k turns every link from k on."""
        # d/da R(a) p = R(a + pi/2) p = (-p_z, p_x) for p = R(a) offset; column k sums links k..n-1
        xs, zs = self._segments(q)
        jx, jz, sx, sz = [], [], 0.0, 0.0
        for x, z in zip(reversed(xs), reversed(zs)):
            sx, sz = sx + x, sz + z
            jx.append(-sz)
            jz.append(sx)
        return np.array([jx[::-1], jz[::-1]])
