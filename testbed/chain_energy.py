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

__all__ = ["ChainEnergy", "chain_storage"]


class ChainEnergy:
    """``energy(theta (n,) rad, theta_dot (n,) rad/s) -> J``: the same per state, for a
    tank's dissipation credit at the loop rate (controllers.VectorCreditTank); a scratch
    MjData of the rig's model, the rig's own state untouched."""

    def __init__(self, rig):
        self.model, self.data = rig.model, mujoco.MjData(rig.model)
        self.qpos, self.loads = [j.load_qpos for j in rig.joints], [j.load_dof for j in rig.joints]
        self.G = np.asarray(rig.link_moments, dtype=float)
        self._M = np.zeros((rig.model.nv, rig.model.nv))

    def kinetic(self, q, w) -> float:
        m, d = self.model, self.data
        d.qpos[self.qpos] = q
        # the inertia needs only the kinematics and the composite rigid bodies
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        mujoco.mj_fullM(m, d, self._M)
        return float(0.5 * w @ self._M[np.ix_(self.loads, self.loads)] @ w)

    def __call__(self, theta, theta_dot) -> float:
        q, w = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
        return self.kinetic(q, w) + float(np.sum(self.G * (1.0 - np.cos(np.cumsum(q)))))


def chain_storage(rig, theta, theta_dot) -> np.ndarray:
    """Load kinetic + gravity energy (J) per sample; theta rad, theta_dot rad/s, (samples, n)."""
    theta, theta_dot = np.atleast_2d(np.asarray(theta, float)), np.atleast_2d(np.asarray(theta_dot, float))
    if theta.shape != theta_dot.shape or theta.shape[1] != rig.n:
        raise ValueError(f"theta and theta_dot must be (samples, {rig.n}) arrays, got {theta.shape} and "
                         f"{theta_dot.shape}")
    energy = ChainEnergy(rig)
    kinetic = np.array([energy.kinetic(q, w) for q, w in zip(theta, theta_dot)])
    phi = np.cumsum(theta, axis=1)
    return kinetic + np.sum(np.asarray(rig.link_moments) * (1.0 - np.cos(phi)), axis=1)
