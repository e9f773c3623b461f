"""Gravity on a planar chain of n series-elastic joints, in floats for the 1 kHz loop.

The rig's joints turn about parallel horizontal axes and every link's centre of mass
(and a mounted payload's) lies on the line from its joint to the next (the actuator and
models/arm2.xml; docs/arm.md section 3).  With phi_j = q_1 + .. + q_j the absolute
angle of link j from hanging, the gravity potential is V = sum_j G_j (1 - cos phi_j),
so the torque gravity puts on joint k is

    tau_g,k(q) = -sum_{j >= k} G_j sin phi_j,

and G_k = mgr_k - mgr_{k+1} (N m): mgr_k is m g r of everything joint k carries (mass
times g times the distance of its centre of mass from axis k, all links hanging),
mgr_{n+1} = 0.  For n = 1 this is the actuator's -m g r sin(theta), in the same float
operations.  The law of each load joint's dry friction follows |tau_g,k| (testbed.friction).
"""
from __future__ import annotations

import math
from typing import Sequence

__all__ = ["link_moments", "gravity_loads", "gravity_loads_for"]


def link_moments(mgr: Sequence[float]) -> list[float]:
    """G_j = mgr_j - mgr_{j+1} (N m) from the per-joint m g r (N m); the last is mgr_n."""
    n = len(mgr)
    return [mgr[j] - mgr[j + 1] if j + 1 < n else mgr[j] for j in range(n)]


def gravity_loads(G: Sequence[float], q: Sequence[float], sin=math.sin) -> list[float]:
    """sum_{j >= k} G_j sin phi_j per joint k (N m): the torque that holds the pose
    against gravity (gravity's own is its negative).  Sums run from the tip inward and
    start from the last term (no 0.0 added: n = 1 is exactly G_1 sin q_1)."""
    n = len(q)
    terms, phi = [], q[0]
    for j in range(n):
        if j:
            phi = phi + q[j]
        terms.append(G[j] * sin(phi))
    out = [0.0] * n
    acc = terms[n - 1]
    out[n - 1] = acc
    for k in range(n - 2, -1, -1):
        acc = terms[k] + acc
        out[k] = acc
    return out


def _one_link(G: Sequence[float], q: Sequence[float], sin=math.sin) -> list[float]:
    return [G[0] * sin(q[0])]


def gravity_loads_for(n: int):
    """``gravity_loads`` for an n-joint chain: for n = 1 the same single product without the
    loops' lists (the 1 kHz loop calls it every step: 3.9 against 0.6 us here)."""
    return _one_link if n == 1 else gravity_loads
