"""The storage of an n-joint arm's links behind ideal torque sources, J (docs/arm.md section 12).

The n-joint form of ``Rig.storage_energy`` (paper Section VI: S = 1/2 theta_dot' M(theta)
theta_dot + V_g): the kinetic energy of the load side, with M(theta) the (n, n) block of
MuJoCo's joint-space inertia over the load joints at each pose (``mj_fullM``), and the
gravity potential V_g = sum_j G_j (1 - cos phi_j) of testbed.chain (no payload mounted).
The rotors' spin and the springs lie inside the torque sources, as for n = 1.
"""
from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["chain_storage"]


def chain_storage(rig, theta, theta_dot) -> np.ndarray:
    """Load kinetic + gravity energy (J) per sample; theta rad, theta_dot rad/s, (samples, n)."""
    theta, theta_dot = np.atleast_2d(np.asarray(theta, float)), np.atleast_2d(np.asarray(theta_dot, float))
    if theta.shape != theta_dot.shape or theta.shape[1] != rig.n:
        raise ValueError(f"theta and theta_dot must be (samples, {rig.n}) arrays, got {theta.shape} and "
                         f"{theta_dot.shape}")
    m = rig.model
    d = mujoco.MjData(m)  # a scratch copy: the rig's own state is left as it is
    qpos, loads = [j.load_qpos for j in rig.joints], [j.load_dof for j in rig.joints]
    M = np.zeros((m.nv, m.nv))
    kinetic = np.empty(len(theta))
    for i, (q, w) in enumerate(zip(theta, theta_dot)):
        d.qpos[qpos] = q
        # the inertia needs only the kinematics and the composite rigid bodies
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        mujoco.mj_fullM(m, d, M)
        kinetic[i] = 0.5 * w @ M[np.ix_(loads, loads)] @ w
    phi = np.cumsum(theta, axis=1)
    return kinetic + np.sum(np.asarray(rig.link_moments) * (1.0 - np.cos(phi)), axis=1)
