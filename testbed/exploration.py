"""A quasi-static exploration path for n joints: two incommensurate sines per joint.

The 1-DOF protocol (:class:`testbed.identification.ExplorationReference`) sweeps one
angle with one sine; an arm must cover its workspace, the square of joint angles, and
one sine per joint traces a closed Lissajous curve that leaves holes when the periods
are commensurate.  Here joint k follows

    q_ref,k(t) = a_k1 sin(2 pi t / T_k1) + a_k2 sin(2 pi t / T_k2 + phi_k),

with every period ratio irrational (powers of the golden ratio and of sqrt 2), so the
path is not periodic and fills the square densely over time (Weyl); its speed stays
of the 1-DOF sweep's order (the amplitudes over the periods), so the run stays
quasi-static.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PathReference", "ThereAndBack", "GOLDEN"]

#: The golden ratio: the "most irrational" period ratio (its continued fraction is all 1s).
GOLDEN = (1.0 + math.sqrt(5.0)) / 2.0


@dataclass(frozen=True)
class PathReference:
    """q_ref(t) (rad, shape (n,)) of the module docstring.

    amplitudes : ((a_11, a_12), .., (a_n1, a_n2)) rad; a_k1 + a_k2 within the joint's
        1.5 rad range of motion.
    periods : ((T_11, T_12), ..) s.
    phases : phi_k, rad.
    """

    amplitudes: tuple[tuple[float, float], ...]
    periods: tuple[tuple[float, float], ...]
    phases: tuple[float, ...]

    def __post_init__(self):
        n = len(self.amplitudes)
        if n < 1 or len(self.periods) != n or len(self.phases) != n:
            raise ValueError("PathReference needs one (a1, a2), one (T1, T2) and one phase per joint")
        for (a1, a2), (p1, p2) in zip(self.amplitudes, self.periods):
            if not (a1 >= 0 and a2 >= 0 and a1 + a2 <= 1.5):
                raise ValueError(f"amplitudes {a1}, {a2} rad: each >= 0 and their sum within the 1.5 rad range")
            if not (p1 > 0 and p2 > 0):
                raise ValueError(f"periods must be positive, got {p1}, {p2} s")

    @classmethod
    def covering(cls, n: int, period: float = 8.25, amplitude: float = 1.3) -> "PathReference":
        """The default path for n joints: base period ``period`` s (the 1-DOF sweep's), joint
        k's periods period * sqrt2^(k-1) and that over GOLDEN, amplitude split 2:1, no
        phase (the path starts at the home pose)."""
        per = [period * math.sqrt(2.0) ** k for k in range(n)]
        return cls(amplitudes=tuple((amplitude * 2 / 3, amplitude / 3) for _ in range(n)),
                   periods=tuple((p, p / GOLDEN) for p in per),
                   phases=(0.0,) * n)  # q_ref(0) = 0: the rig starts at rest at home

    def __call__(self, t: float) -> np.ndarray:
        """q_ref(t), rad."""
        return np.array(self.state(t)[0])

    def velocity(self, t: float) -> np.ndarray:
        """dq_ref/dt, rad/s."""
        return np.array(self.state(t)[1])

    def state(self, t: float) -> tuple[list, list]:
        """(q_ref(t) rad, dq_ref/dt rad/s) as lists of floats: what a controller at the control
        rate reads (no arrays of n values built per step)."""
        q, v, sin, cos, two_pi = [], [], math.sin, math.cos, 2 * math.pi
        for (a1, a2), (p1, p2), ph in zip(self.amplitudes, self.periods, self.phases):
            q.append(a1 * sin(two_pi * t / p1) + a2 * sin(two_pi * t / p2 + ph))
            v.append(a1 * (two_pi / p1) * cos(two_pi * t / p1) + a2 * (two_pi / p2) * cos(two_pi * t / p2 + ph))
        return q, v


@dataclass(frozen=True)
class ThereAndBack:
    """``reference`` until ``turn`` s, then the same path backwards in time: q_ref(2 turn - t)
    (rad), its velocity negated.  Every pose of the outward path is passed again in the other
    direction, so a position-only model fitted to the run sees each pose's dry friction with
    both signs (docs/arm.md section 9); continuous at the turn, where the velocity reverses."""

    reference: PathReference
    turn: float

    def __post_init__(self):
        if not self.turn > 0:
            raise ValueError(f"the turn must be a positive time in s, got {self.turn!r}")

    def __call__(self, t: float) -> np.ndarray:
        """q_ref(t), rad."""
        return self.reference(t if t <= self.turn else 2.0 * self.turn - t)

    def velocity(self, t: float) -> np.ndarray:
        """dq_ref/dt, rad/s."""
        return self.reference.velocity(t) if t <= self.turn else -self.reference.velocity(2.0 * self.turn - t)

    def state(self, t: float) -> tuple[list, list]:
        """(q_ref(t) rad, dq_ref/dt rad/s) as lists of floats (``PathReference.state``)."""
        if t <= self.turn:
            return self.reference.state(t)
        q, v = self.reference.state(2.0 * self.turn - t)
        return q, [-x for x in v]
