"""The two-joint arm (models/arm2.xml) in closed form, derived by hand from the model's
numbers: a planar serial chain in the x-z plane, written without any MuJoCo dynamics call.

Only the model's parameter arrays are read (body masses, centres of mass, inertias,
positions, armatures, spring stiffnesses, gravity); kinematics, mass matrix, gravity
torques and their Hessian, and the energy are the textbook expressions below.  The tests
compare MuJoCo's simulation against them (tests/testbed/test_arm2_model.py).

Generalized coordinates x = (motor_1, load_1, motor_2, load_2) (rad), all relative
angles (docs/arm.md section 1).  Planar points are (x, z) in m; a positive angle a turns
(x, z) by R(a) = [[cos a, -sin a], [sin a, cos a]] (about world -y: a link hanging along
-z swings towards +x).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["ArmParams", "Body", "drot", "params_from_model", "payload_body", "rot"]

#: x index of each joint
M1, Q1, M2, Q2 = 0, 1, 2, 3


def rot(a: float) -> np.ndarray:
    """R(a) on (x, z)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s], [s, c]])


def drot(a: float) -> np.ndarray:
    """dR/da = R(a + pi/2)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, -c], [c, -s]])


@dataclass(frozen=True)
class Body:
    """A rigid body of the chain.

    link : 1 rides on link 1 (turns with q1), 2 on link 2 (q1 + q2), 0 the frame.
    r : its centre of mass in its link's frame, (x, z), m.
    spin : the motor coordinate of a rotor (its angle adds to its link's), else None.
    """

    name: str
    link: int
    mass: float  # kg
    r: tuple[float, float]
    inertia: float  # kg m^2 about its centre of mass, about the hinge direction
    spin: int | None = None


@dataclass(frozen=True)
class ArmParams:
    """The chain's numbers, as read from the model."""

    bodies: tuple[Body, ...]
    elbow: tuple[float, float]  # link 2's hinge in link 1's frame, (x, z), m
    armature: tuple[float, float, float, float]  # kg m^2 per coordinate of x
    k: tuple[float, float]  # spring stiffnesses, N m/rad
    g: float  # m/s^2

    def with_body(self, body: Body) -> "ArmParams":
        """These numbers and one body more (a mounted payload)."""
        return ArmParams(self.bodies + (body,), self.elbow, self.armature, self.k, self.g)

    # ------------------------------------------------------------ kinematics
    def com(self, b: Body, q1: float, q2: float) -> np.ndarray:
        """World (x, z) of b's centre of mass (the shoulder axis at the origin)."""
        r = np.array(b.r)
        if b.link == 0:
            return r
        if b.link == 1:
            return rot(q1) @ r
        return rot(q1) @ np.array(self.elbow) + rot(q1 + q2) @ r

    def jacobian(self, b: Body, q1: float, q2: float) -> tuple[np.ndarray, np.ndarray]:
        """(d com / dx as 2 x 4, d omega / dx as 4): the body's velocity map."""
        r, e = np.array(b.r), np.array(self.elbow)
        Jp, Jw = np.zeros((2, 4)), np.zeros(4)
        if b.link >= 1:
            Jw[Q1] = 1.0
        if b.link == 1:
            Jp[:, Q1] = drot(q1) @ r
        if b.link == 2:
            Jp[:, Q1] = drot(q1) @ e + drot(q1 + q2) @ r
            Jp[:, Q2] = drot(q1 + q2) @ r
            Jw[Q2] = 1.0
        if b.spin is not None:
            Jw[b.spin] = 1.0  # rotor k turns with its link plus its motor angle
        return Jp, Jw

    # --------------------------------------------------------------- dynamics
    def mass_matrix(self, q1: float, q2: float) -> np.ndarray:
        """M(q) = sum_b m_b Jp' Jp + I_b Jw Jw' + diag(armature), kg m^2."""
        M = np.diag(np.array(self.armature, float))
        for b in self.bodies:
            Jp, Jw = self.jacobian(b, q1, q2)
            M += b.mass * Jp.T @ Jp + b.inertia * np.outer(Jw, Jw)
        return M

    def gravity_potential(self, q1: float, q2: float) -> float:
        """V_g = sum_b m_b g z_b, J (z up)."""
        return sum(b.mass * self.g * self.com(b, q1, q2)[1] for b in self.bodies)

    def gravity_torque(self, q1: float, q2: float) -> np.ndarray:
        """dV_g/dx (N m, 4): the torque each coordinate must supply to hold the pose;
        gravity's own generalized force is its negative."""
        G = np.zeros(4)
        for b in self.bodies:
            Jp, _ = self.jacobian(b, q1, q2)
            G += b.mass * self.g * Jp[1]
        return G

    def gravity_hessian(self, q1: float, q2: float) -> np.ndarray:
        """d^2 V_g / dx^2 (N m/rad, 4 x 4), with R'' = -R."""
        H = np.zeros((4, 4))
        e = np.array(self.elbow)
        for b in self.bodies:
            r, w = np.array(b.r), b.mass * self.g
            if b.link == 1:
                H[Q1, Q1] += -w * (rot(q1) @ r)[1]
            elif b.link == 2:
                tip = (rot(q1 + q2) @ r)[1]
                H[Q1, Q1] += -w * ((rot(q1) @ e)[1] + tip)
                H[Q1, Q2] += -w * tip
                H[Q2, Q1] += -w * tip
                H[Q2, Q2] += -w * tip
        return H

    def spring_stiffness(self) -> np.ndarray:
        """d^2/dx^2 of 1/2 k_1 (m1 - q1)^2 + 1/2 k_2 (m2 - q2)^2, N m/rad."""
        K = np.zeros((4, 4))
        for k, (m, q) in zip(self.k, ((M1, Q1), (M2, Q2))):
            K[np.ix_([m, q], [m, q])] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
        return K

    def energy(self, x: np.ndarray, v: np.ndarray) -> float:
        """Kinetic + gravity + spring energy at coordinates x (rad) and rates v (rad/s), J."""
        T = 0.5 * v @ self.mass_matrix(x[Q1], x[Q2]) @ v
        springs = 0.5 * self.k[0] * (x[M1] - x[Q1]) ** 2 + 0.5 * self.k[1] * (x[M2] - x[Q2]) ** 2
        return float(T + self.gravity_potential(x[Q1], x[Q2]) + springs)


def _planar(v) -> tuple[float, float]:
    return (float(v[0]), float(v[2]))


def _inertia_about_hinge(model: mujoco.MjModel, body: int) -> float:
    """The body's inertia about its centre of mass, about the y direction, kg m^2
    (principal inertias turned by body_iquat into the body frame)."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[body])
    R = R.reshape(3, 3)
    return float((R @ np.diag(model.body_inertia[body]) @ R.T)[1, 1])


def params_from_model(model: mujoco.MjModel) -> ArmParams:
    """The chain's numbers from the compiled model's parameter arrays (no dynamics).

    Requires what models/arm2.xml holds: bodies unrotated relative to their parents
    (checked), every hinge at its body's origin (checked) about world -y (checked).
    """
    name = lambda kind, n: mujoco.mj_name2id(model, kind, n)  # noqa: E731
    B, J = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT
    for j in ("motor_1_joint", "load_1_joint", "motor_2_joint", "load_2_joint"):
        jid = name(J, j)
        assert np.allclose(model.jnt_pos[jid], 0) and np.allclose(model.jnt_axis[jid], (0, -1, 0)), j
    spec = (("rotor_1", 0, M1), ("link_1", 1, None), ("rotor_2", 1, M2), ("link_2", 2, None), ("pad", 2, None))
    bodies = []
    for n, link, spin in spec:
        b = name(B, n)
        assert np.allclose(model.body_quat[b], (1, 0, 0, 0)), n
        # centre of mass in its link's frame: the body's offset (pad: on link 2; rotor 2:
        # on link 1) plus its ipos; link bodies sit at their own hinge (offset 0 in-frame)
        offset = model.body_pos[b] if n in ("pad", "rotor_2", "rotor_1") else np.zeros(3)
        bodies.append(Body(n, link, float(model.body_mass[b]), _planar(offset + model.body_ipos[b]),
                           _inertia_about_hinge(model, b), spin))
    dof = lambda j: int(model.jnt_dofadr[name(J, j)])  # noqa: E731
    arm = tuple(float(model.dof_armature[dof(j)])
                for j in ("motor_1_joint", "load_1_joint", "motor_2_joint", "load_2_joint"))
    T = mujoco.mjtObj.mjOBJ_TENDON
    k = tuple(float(model.tendon_stiffness[name(T, t)]) for t in ("spring_1", "spring_2"))
    return ArmParams(tuple(bodies), _planar(model.body_pos[name(B, "link_2")]), arm, k,
                     float(np.linalg.norm(model.opt.gravity)))


def payload_body(model: mujoco.MjModel, k: int) -> Body:
    """Payload k mounted at the tip flange (site payload_mount on link 2), as a body of link 2."""
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"payload_{k}")
    s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "payload_mount")
    return Body(f"payload_{k}", 2, float(model.body_mass[b]), _planar(model.site_pos[s]),
                _inertia_about_hinge(model, b))
