"""The simulated actuator as a rig: a MuJoCo physics wrapper with named readouts.

Ids are resolved once (:func:`testbed.model.load_model`); readouts are in SI units and
named from the physics.  True-state readouts are ground truth for tests and
summaries; what a controller sees goes through :class:`testbed.sensors.SensorModel`
inside :func:`testbed.loop.run`.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np

from .chain import gravity_loads, link_moments
from .friction import LoadFriction
from .model import ModelError, load_model
from .payloads import PayloadRack
from .sensors import SensorModel
from .torque_loop import TorqueLoopGains

__all__ = ["Rig", "RigConfig"]


@dataclass(frozen=True)
class RigConfig:
    """Everything about the rig that is not in the model file."""

    #: None: built from the model (floor f_c(0), m g r); n > 1: one law for every joint
    #: (each resolved with its joint's floor and m g r) or a tuple of n laws
    friction: LoadFriction | tuple[LoadFriction, ...] | None = None
    sensors: SensorModel = field(default_factory=SensorModel)
    torque_loop: TorqueLoopGains = field(default_factory=TorqueLoopGains)


class Rig:
    """One simulated actuator, or arm of n series-elastic joints (n read from the model,
    testbed.joints; per-joint values are floats for n = 1 and arrays (n,) for n > 1).

    Parameters
    ----------
    model_path : MJCF scene file; default ``models/scene.xml`` (the actuator of
        ``models/actuator.xml`` on its bench).
    config : friction (one law for every joint, or one per joint), sensor and torque-loop
        parameters.
    """

    def __init__(self, model_path: str | os.PathLike | None = None, config: RigConfig | None = None):
        self.model, self.ids = load_model(model_path)
        self.data = mujoco.MjData(self.model)
        m, ids = self.model, self.ids
        self.model_path = str(model_path) if model_path is not None else None
        self.dt = float(m.opt.timestep)
        #: number of series-elastic joints (testbed.joints); per-joint values below are
        #: floats for n = 1 and arrays of shape (n,) for n > 1
        self.n = ids.n
        self.joints = ids.joints
        self.k_springs = tuple(float(m.tendon_stiffness[j.spring_tendon]) for j in self.joints)
        for j, k in zip(self.joints, self.k_springs):
            if not k > 0:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, j.spring_tendon)
                raise ModelError(f"tendon {name!r} needs a positive stiffness (the series spring)")
        self.tau_maxes = tuple(self._tau_max(j) for j in self.joints)
        self.k_spring, self.tau_max = self.per_joint(self.k_springs), self.per_joint(self.tau_maxes)
        self._key_home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        self._armature0 = m.dof_armature.copy()
        # Geometry at the reference pose qpos0, for m g r and the contact-site lever.
        d = self.data
        mujoco.mj_forward(m, d)
        geometry = [self._joint_geometry(j) for j in self.joints]
        axes, anchors, masses, mgrs, radii = (list(x) for x in zip(*geometry))
        self.axis, self.anchor = (axes[0], anchors[0]) if self.n == 1 else (np.array(axes), np.array(anchors))
        self.load_mass, self.mgr, self.contact_radius = (self.per_joint(x) for x in (masses, mgrs, radii))
        #: G_k (N m) of testbed.chain: the link moments of the planar chain, no payload
        self.link_moments = tuple(link_moments(mgrs))
        self._refresh_inertia()
        self._lever0 = m.body_pos[ids.pad_body].copy()
        # centre distance of mallet head and striker at contact along the tangent (m)
        self._strike_reach = float(m.geom_size[ids.mallet_head_geom][0] + m.geom_size[ids.striker_geom][0])
        #: Where the mallet waits between throws (world m): the scene's mallet pose, qpos0.
        self.mallet_park = tuple(float(x) for x in m.qpos0[ids.mallet_qpos:ids.mallet_qpos + 3])
        self._mallet_rest = m.qpos0[ids.mallet_qpos:ids.mallet_qpos + 7].copy()  # pos + quat
        self.config = self._resolved_config(config or RigConfig(), mgrs)
        #: tau_ext of the last joint (the only one for n = 1) = sum(c * data.sensordata[a]
        #: for a, c in tau_ext_terms): the sensor addresses and coefficients (N m per N,
        #: N m per N m); the pad is rigid on the last link, so c is the same at every pose.
        self.tau_ext_terms: tuple[tuple[int, float], ...] = self._tau_ext_terms_at_qpos0(axes[-1], anchors[-1])
        # push_pad's views and constants, as Python floats for its per-step use
        self._pad_force = d.xfrc_applied[ids.pad_body]
        self._pad_pushed = True  # unknown: the first release writes the zeros
        self._pad_xipos = d.xipos[ids.pad_body]
        self._anchor_xyz = tuple(float(x) for x in anchors[-1])
        self._axis_xyz = tuple(float(x) for x in axes[-1])
        self._lever_sq = radii[-1] ** 2
        #: The payloads of the model and the one mounted (testbed/payloads.py).
        self.payloads = PayloadRack(m, d, ids.load_body, self.mgr, self.load_inertia,
                                    [j.load_joint for j in self.joints])
        self.reset()

    def per_joint(self, values):
        """``values`` (one per joint) as the rig's readouts carry them: a float for n = 1,
        a read-only array of shape (n,) for n > 1."""
        if self.n == 1:
            return float(values[0])
        a = np.array(values, dtype=float)
        a.flags.writeable = False
        return a

    def _tau_max(self, j) -> float:
        """The drive's symmetric limit, N m (1e9 when unlimited)."""
        m = self.model
        lo, hi = m.actuator_ctrlrange[j.motor_actuator]
        return float(min(-lo, hi)) if m.actuator_ctrllimited[j.motor_actuator] else 1e9

    def _joint_geometry(self, j) -> tuple:
        """(axis, anchor, carried mass kg, m g r N m, pad lever m) of joint j at qpos0."""
        m, d = self.model, self.data
        axis, anchor = d.xaxis[j.load_joint].copy(), d.xanchor[j.load_joint].copy()
        com = d.subtree_com[j.load_body] - anchor
        mass = float(m.body_subtreemass[j.load_body])
        g = float(np.linalg.norm(m.opt.gravity))
        mgr = mass * g * float(np.linalg.norm(com - np.dot(com, axis) * axis))
        lever = d.xipos[self.ids.pad_body] - anchor
        return axis, anchor, mass, mgr, float(np.linalg.norm(lever - np.dot(lever, axis) * axis))

    def _resolved_config(self, cfg: RigConfig, mgrs: list[float]) -> RigConfig:
        """The config with each joint's friction law resolved from the model."""
        m, laws = self.model, cfg.friction
        if not isinstance(laws, tuple):
            laws = (laws,) * self.n
        if len(laws) != self.n:
            raise ValueError(f"RigConfig.friction has {len(laws)} laws for {self.n} joints: give one or {self.n}")
        for law in laws:
            if law is not None and type(law) is not LoadFriction:
                # testbed.loop inlines LoadFriction.level in the 1 kHz step: a subclass's law would be ignored
                raise TypeError("RigConfig.friction must be a LoadFriction (the loop inlines its law)")
        # each law's floor is the model's frictionloss of its load joint, its m g r the model's
        resolved = tuple((law or LoadFriction()).resolved(c0=float(m.dof_frictionloss[j.load_dof]), mgr=mgr)
                         for law, j, mgr in zip(laws, self.joints, mgrs))
        #: the friction laws per joint (the loop's); ``config.friction`` is the one law for n = 1
        self.frictions = resolved
        return RigConfig(friction=resolved[0] if self.n == 1 else resolved, sensors=cfg.sensors,
                         torque_loop=cfg.torque_loop)

    def _tau_ext_terms_at_qpos0(self, axis: np.ndarray, anchor: np.ndarray) -> tuple[tuple[int, float], ...]:
        """tau_ext = c . [force; torque] with the readings in the site frame.

        The sensor reads what the pad exerts on the link, minus the external load on the
        pad, so the external torque about the axis is -(a x p) . F - a . T in world
        terms; the site turns with the link, so c is the same at every angle.
        """
        d, ids = self.data, self.ids
        R = d.site_xmat[ids.contact_site].reshape(3, 3)  # site -> world
        p = d.site_xpos[ids.contact_site] - anchor
        c = np.concatenate([-(R.T @ np.cross(axis, p)), -(R.T @ axis)])
        adr = [ids.force_adr + k for k in range(3)] + [ids.torque_adr + k for k in range(3)]
        return tuple((a, float(ci)) for a, ci in zip(adr, c) if abs(ci) > 1e-12)

    # ---------------------------------------------------------------- set-up
    def actuator_energy(self, theta, theta_dot, theta_motor, theta_motor_dot) -> np.ndarray:
        """Physical energy of the actuator (rotor, spring, load), J; arrays or floats.

        Kinetic 1/2 qdot' M qdot with the constant 2x2 inertia of the two coaxial hinges,
        spring 1/2 k_s (theta_motor - theta)^2, gravity m g r (1 - cos theta) (1-DOF: the
        load's centre of mass turns in a vertical plane).  Mallet and probe are
        environment and not included.  n = 1 only (the arm's inertia depends on the pose).
        """
        self._one_dof("actuator_energy")
        qm, ql = np.broadcast_arrays(np.asarray(theta_motor_dot, float), np.asarray(theta_dot, float))
        M = self.actuator_inertia
        rotor = 0.5 * M[0, 0] * qm ** 2 + M[0, 1] * qm * ql
        spring = 0.5 * self.k_spring * (np.asarray(theta_motor, float) - np.asarray(theta, float)) ** 2
        return rotor + spring + self.storage_energy(theta, theta_dot)

    def storage_energy(self, theta, theta_dot) -> np.ndarray:
        """The physical part of the port's storage function, J: load kinetic + gravity.

        The storage of the load behind an ideal torque source (paper Section VI: S =
        1/2 M theta_dot^2 + V_g + the feedforward's potential).  The SEA's own energy,
        rotor kinetic and spring, lies inside the torque source: the motor puts it in
        and takes it out.  Counting the rotor's flags a passive impedance controller
        active by 0.05-0.07 J per mallet strike; the torque loop's tracking error that
        remains is what the verdict's tolerance absorbs (measured: 1e-4 J).  n = 1 only.
        """
        self._one_dof("storage_energy")
        M = self.actuator_inertia
        return 0.5 * M[1, 1] * np.asarray(theta_dot, float) ** 2 + self.mgr * (1.0 - np.cos(theta))

    def _refresh_inertia(self) -> None:
        """Load inertia and the 2x2 (motor, load) inertia, kg m^2, from the mass matrix.

        Constant for coaxial hinges; recomputed after :meth:`clamp` changes an armature.
        For n > 1: the (n, n) load block and the (2n, 2n) block (motors, loads) at the
        data's pose (qpos0 when built; they change with the pose).
        """
        mujoco.mj_forward(self.model, self.data)
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, M)  # mujoco 4: mjData.qM is gone
        motors, loads = [j.motor_dof for j in self.joints], [j.load_dof for j in self.joints]
        pair = motors + loads
        self.actuator_inertia = M[np.ix_(pair, pair)].copy()
        self.load_inertia = float(M[loads[0], loads[0]]) if self.n == 1 else M[np.ix_(loads, loads)].copy()

    def _one_dof(self, what: str) -> None:
        if self.n != 1:
            raise ValueError(f"Rig.{what} is for the 1-DOF actuator; this model has {self.n} joints "
                             "(the n-joint form is issue 21's controllers item)")

    def _q(self, value, name: str) -> list[float]:
        """A per-joint argument as n floats (a number for n = 1, n numbers for n > 1)."""
        v = np.atleast_1d(np.asarray(value, dtype=float))
        if v.shape == (1,):
            v = np.repeat(v, self.n)
        if v.shape != (self.n,):
            raise ValueError(f"{name} needs {self.n} value(s) (one per joint), got shape {np.shape(value)}")
        return [float(x) for x in v]

    def reset(self, theta=0.0, theta_motor=None, theta_dot=0.0) -> None:
        """Home keyframe, load at ``theta`` (rad) moving at ``theta_dot`` (rad/s),
        with the payload of ``payloads.mode`` mounted (n > 1: n values each, or one
        number for all joints).

        The motor angle defaults to the one whose spring torque holds gravity (with
        the payload), so the rig starts in equilibrium; the motor turns with the load
        (spring unloaded).
        """
        m, d, ids = self.model, self.data, self.ids
        if self._key_home >= 0:
            mujoco.mj_resetDataKeyframe(m, d, self._key_home)
        else:
            mujoco.mj_resetData(m, d)
        self._pad_pushed = True  # write the first release's zeros whatever came before
        q, v = self._q(theta, "theta"), self._q(theta_dot, "theta_dot")
        if theta_motor is None:
            # the spring torque that holds gravity (testbed.chain), payload included
            hold = gravity_loads(link_moments(self.payloads.mgrs()), q)
            motor = [qk + hk / k for qk, hk, k in zip(q, hold, self.k_springs)]
        else:
            motor = self._q(theta_motor, "theta_motor")
        for j, qk, mk, vk in zip(self.joints, q, motor, v):
            d.qpos[j.load_qpos] = qk
            d.qpos[j.motor_qpos] = mk
            d.qvel[j.load_dof] = d.qvel[j.motor_dof] = vk
        self.park_mallet()
        d.eq_active[ids.probe_eq] = 0
        if self.n == 1:  # the probe's circle: the actuator's (issue 21 item 5 brings the arm's)
            self.place_probe(theta)
        self.payloads.select(self.payloads.mode)
        mujoco.mj_forward(m, d)

    def park_mallet(self) -> None:
        """Put the mallet at rest out of reach, at :attr:`mallet_park` (the scene's pose)."""
        d, a = self.data, self.ids.mallet_qpos
        d.qpos[a:a + 7] = self._mallet_rest
        d.qvel[self.ids.mallet_dof:self.ids.mallet_dof + 6] = 0.0

    def contact_point(self, theta: float) -> np.ndarray:
        """World position (m) of the contact site's centre at load angle theta (rad)."""
        return self.contact_points((theta,))[0]

    def contact_points(self, theta) -> np.ndarray:
        """World positions (m), shape (n, 3), of the contact site's centre at the load
        angles ``theta`` (rad, a sequence of n): a probe schedule's targets at once.  1-DOF."""
        self._one_dof("contact_points")
        # cos/sin from math, the same function for a single point and for a schedule
        c = np.array([math.cos(x) for x in theta]).reshape(-1, 1)
        s = np.array([math.sin(x) for x in theta]).reshape(-1, 1)
        # Rotate the reference lever (theta = 0) about the axis (Rodrigues).
        v, a = self._lever0, self.axis
        return self.anchor + v * c + np.cross(a, v) * s + a * np.dot(a, v) * (1 - c)

    def tangent(self, theta: float) -> np.ndarray:
        """Unit tangent (world) of the contact site's circle at theta (rad)."""
        t = np.cross(self.axis, self.contact_point(theta) - self.anchor)
        return t / np.linalg.norm(t)

    def place_probe(self, theta: float) -> None:
        """Move the probe to the contact site's point at angle theta (rad)."""
        self.data.mocap_pos[self.ids.probe_mocap] = self.contact_point(theta)

    def push_pad(self, tau: float) -> None:
        """Push the contact pad with the torque ``tau`` about the axis (N m; 0 lets go).

        The force is perpendicular to the lever, |F| = tau / r, at the pad's centre of
        mass (``xfrc_applied``), with the lever of the last ``mj_forward``/``mj_step``;
        the contact-site sensor measures it.  It acts until the next call or reset.
        Cheap enough to call every physics step (the hand and the wall do).
        """
        f = self._pad_force
        if tau == 0.0:
            if self._pad_pushed:  # zeros over zeros: 0.06 us a step saved (of 8.3)
                f[0] = f[1] = f[2] = 0.0
                self._pad_pushed = False
            return
        self._pad_pushed = True
        p, (ox, oy, oz), (ax, ay, az) = self._pad_xipos, self._anchor_xyz, self._axis_xyz
        px, py, pz = p.item(0) - ox, p.item(1) - oy, p.item(2) - oz
        s = tau / self._lever_sq
        f[0] = s * (ay * pz - az * py)
        f[1] = s * (az * px - ax * pz)
        f[2] = s * (ax * py - ay * px)

    def throw_mallet(self, speed: float, side: float = 1.0, standoff: float = 0.02) -> None:
        """Launch the mallet at the striker from ``side`` (+1: pushes towards +theta).  1-DOF."""
        self._one_dof("throw_mallet")
        d, ids = self.data, self.ids
        theta = self.theta()
        tan = self.tangent(theta)
        start = self.data.xipos[ids.pad_body] - side * tan * (self._strike_reach + standoff)
        a, v = ids.mallet_qpos, ids.mallet_dof
        # The free joint's position is the body frame; the head is at its origin.
        d.qpos[a:a + 3] = start
        d.qpos[a + 3:a + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[v:v + 3] = side * speed * tan
        d.qvel[v + 3:v + 6] = 0.0

    def clamp(self, joint: str, clamped: bool = True) -> None:
        """Clamp (or release) the ``"motor"`` or ``"load"`` joint (tests, bench checks).

        A clamp is an overwhelming armature (1e9 kg m^2): the joint stays where it is
        while every force path stays the same, which a constraint would change.
        """
        dofs = {"motor": [j.motor_dof for j in self.joints], "load": [j.load_dof for j in self.joints]}
        if joint not in dofs:
            raise ValueError(f"can clamp 'motor' or 'load' (every joint's), not {joint!r}")
        for dof in dofs[joint]:
            self.model.dof_armature[dof] = 1e9 if clamped else self._armature0[dof]
        # mujoco 4 caches the constant part of the mass matrix (dof_M0): recompute it
        mujoco.mj_setConst(self.model, self.data)
        self._refresh_inertia()

    @property
    def theta_limits(self):
        """Joint limits of the load, rad (the range the state can reach); n > 1: shape (n, 2)."""
        m = self.model
        out = [(float(m.jnt_range[j.load_joint][0]), float(m.jnt_range[j.load_joint][1]))
               if m.jnt_limited[j.load_joint] else (-math.pi, math.pi) for j in self.joints]
        return out[0] if self.n == 1 else np.array(out)

    # -------------------------------------------------------------- readouts
    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self.data.time)

    def theta(self):
        """Load angle, rad (0 hanging down, positive counter-clockwise from the front);
        n > 1: the relative joint angles q_k, shape (n,)."""
        if self.n == 1:
            return float(self.data.qpos[self.ids.load_qpos])
        return self.data.qpos[[j.load_qpos for j in self.joints]].copy()

    def theta_dot(self):
        """Load angular velocity, rad/s (per joint for n > 1)."""
        if self.n == 1:
            return float(self.data.qvel[self.ids.load_dof])
        return self.data.qvel[[j.load_dof for j in self.joints]].copy()

    def theta_motor(self):
        """Motor (rotor) angle, rad, same convention as theta (per joint for n > 1)."""
        if self.n == 1:
            return float(self.data.qpos[self.ids.motor_qpos])
        return self.data.qpos[[j.motor_qpos for j in self.joints]].copy()

    def spring_torque(self):
        """True spring torque on the load, k_s (theta_motor - theta), N m (per joint)."""
        return self.k_spring * (self.theta_motor() - self.theta())

    def tau_ext(self):
        """Ground-truth external torque about each axis from the contact-site sensor, N m
        (a float for n = 1; shape (n,) for n > 1, J(q)^T of the pad's wrench).

        Valid after ``mj_forward``/``mj_step`` (sensors are computed there).
        """
        sd = self.data.sensordata
        last = sum(c * sd[a] for a, c in self.tau_ext_terms)
        if self.n == 1:
            return last
        out = self.external_torques()
        out[-1] = last
        return out

    def external_torques(self) -> np.ndarray:
        """tau_ext_k = (a_k x (p - o_k)) . F + a_k . T (N m, shape (n,)): J(q)^T of the
        wrench F, T that the outside exerts on the pad (the contact sensor's reading turned
        to world, negated: it reads what the pad exerts on the link), p the site, a_k and
        o_k joint k's axis and anchor, all of the last ``mj_forward``/``mj_step`` (the
        pose the sensor was read at).  The loop's per-step reader (:meth:`moment_reader`)."""
        return np.array(self.moment_reader()()[0])

    def moment_reader(self) -> Callable:
        """``read(f=None) -> (tau_ext, tau_f)``: per joint (lists of n floats, N m) the
        external torques of :meth:`external_torques` and, given a world force ``f`` (3,
        N) on the pad's centre of mass, its J(q)^T f; in floats (numpy's cross on 3-vectors
        costs 40 us a call, this 3 us for two joints)."""
        d, ids = self.data, self.ids
        sd, fa, ta, site, pad = d.sensordata, ids.force_adr, ids.torque_adr, ids.contact_site, ids.pad_body
        jnt, xmat, spos, xaxis, xanchor, xipos = ([j.load_joint for j in self.joints], d.site_xmat, d.site_xpos,
                                                  d.xaxis, d.xanchor, d.xipos)

        def moments(px, py, pz, Fx, Fy, Fz, Tx, Ty, Tz) -> list:
            out = []
            for jt in jnt:
                (ax, ay, az), (ox, oy, oz) = xaxis[jt].tolist(), xanchor[jt].tolist()
                rx, ry, rz = px - ox, py - oy, pz - oz
                out.append((ay * rz - az * ry) * Fx + (az * rx - ax * rz) * Fy + (ax * ry - ay * rx) * Fz
                           + ax * Tx + ay * Ty + az * Tz)
            return out

        def read(f=None) -> tuple[list, list | None]:
            r = xmat[site].tolist()  # site -> world, row-major
            fx, fy, fz = sd[fa:fa + 3].tolist()
            tx, ty, tz = sd[ta:ta + 3].tolist()
            ext = moments(*spos[site].tolist(), -(r[0] * fx + r[1] * fy + r[2] * fz),
                          -(r[3] * fx + r[4] * fy + r[5] * fz), -(r[6] * fx + r[7] * fy + r[8] * fz),
                          -(r[0] * tx + r[1] * ty + r[2] * tz), -(r[3] * tx + r[4] * ty + r[5] * tz),
                          -(r[6] * tx + r[7] * ty + r[8] * tz))
            return ext, (moments(*xipos[pad].tolist(), *f, 0.0, 0.0, 0.0) if f is not None else None)
        return read

    def gravity_torque(self, theta):
        """Gravity torque on the load, -m g r sin(theta), N m; n > 1: on each joint,
        -sum_{j>=k} G_j sin(q_1 + .. + q_j) (testbed.chain), ``theta`` of shape (..., n)."""
        if self.n == 1:
            return -self.mgr * np.sin(theta)
        q = np.asarray(theta, dtype=float)
        terms = np.asarray(self.link_moments) * np.sin(np.cumsum(q, axis=-1))
        return -np.flip(np.cumsum(np.flip(terms, -1), axis=-1), -1)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when clean)."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out
