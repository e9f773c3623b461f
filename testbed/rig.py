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

import mujoco
import numpy as np

from .friction import LoadFriction
from .model import ModelError, load_model
from .payloads import PayloadRack
from .sensors import SensorModel
from .torque_loop import TorqueLoopGains

__all__ = ["Rig", "RigConfig"]


@dataclass(frozen=True)
class RigConfig:
    """Everything about the rig that is not in the model file."""

    friction: LoadFriction | None = None  # None: built from the model (floor f_c(0), m g r)
    sensors: SensorModel = field(default_factory=SensorModel)
    torque_loop: TorqueLoopGains = field(default_factory=TorqueLoopGains)


class Rig:
    """One simulated actuator.

    Parameters
    ----------
    model_path : MJCF scene file; default ``models/scene.xml`` (the actuator of
        ``models/actuator.xml`` on its bench).
    config : friction, sensor and torque-loop parameters.
    """

    def __init__(self, model_path: str | os.PathLike | None = None, config: RigConfig | None = None):
        self.model, self.ids = load_model(model_path)
        self.data = mujoco.MjData(self.model)
        m, ids = self.model, self.ids
        self.model_path = str(model_path) if model_path is not None else None
        self.dt = float(m.opt.timestep)
        self.k_spring = float(m.tendon_stiffness[ids.spring_tendon])
        if not self.k_spring > 0:
            raise ModelError("tendon 'spring' needs a positive stiffness (the series spring)")
        lo, hi = m.actuator_ctrlrange[ids.motor_actuator]
        self.tau_max = float(min(-lo, hi)) if m.actuator_ctrllimited[ids.motor_actuator] else 1e9
        self._key_home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        self._armature0 = m.dof_armature.copy()
        # Geometry at the reference pose qpos0, for m g r and the contact-site lever.
        d = self.data
        mujoco.mj_forward(m, d)
        jl = m.dof_jntid[ids.load_dof]
        self.axis = d.xaxis[jl].copy()
        self.anchor = d.xanchor[jl].copy()
        com = d.subtree_com[ids.load_body] - self.anchor
        self.load_mass = float(m.body_subtreemass[ids.load_body])
        g = float(np.linalg.norm(m.opt.gravity))
        self.mgr = self.load_mass * g * float(np.linalg.norm(com - np.dot(com, self.axis) * self.axis))
        lever = d.xipos[ids.pad_body] - self.anchor
        self.contact_radius = float(np.linalg.norm(lever - np.dot(lever, self.axis) * self.axis))
        self._refresh_inertia()
        self._lever0 = m.body_pos[ids.pad_body].copy()
        # centre distance of mallet head and striker at contact along the tangent (m)
        self._strike_reach = float(m.geom_size[ids.mallet_head_geom][0] + m.geom_size[ids.striker_geom][0])
        #: Where the mallet waits between throws (world m): the scene's mallet pose, qpos0.
        self.mallet_park = tuple(float(x) for x in m.qpos0[ids.mallet_qpos:ids.mallet_qpos + 3])
        self._mallet_rest = m.qpos0[ids.mallet_qpos:ids.mallet_qpos + 7].copy()  # pos + quat
        cfg = config or RigConfig()
        if cfg.friction is not None and type(cfg.friction) is not LoadFriction:
            # testbed.loop inlines LoadFriction.level in the 1 kHz step: a subclass's law would be ignored
            raise TypeError("RigConfig.friction must be a LoadFriction (the loop inlines its law)")
        # the law's floor is the model's frictionloss of the load joint, its m g r the model's
        self.config = RigConfig(friction=(cfg.friction or LoadFriction()).resolved(
            c0=float(m.dof_frictionloss[ids.load_dof]), mgr=self.mgr),
            sensors=cfg.sensors, torque_loop=cfg.torque_loop)
        #: tau_ext = sum(c * data.sensordata[a] for a, c in tau_ext_terms): the sensor
        #: addresses and coefficients (N m per N, N m per N m) of the external torque.
        self.tau_ext_terms: tuple[tuple[int, float], ...] = self._tau_ext_terms_at_qpos0()
        # push_pad's views and constants, as Python floats for its per-step use
        self._pad_force = d.xfrc_applied[ids.pad_body]
        self._pad_pushed = True  # unknown: the first release writes the zeros
        self._pad_xipos = d.xipos[ids.pad_body]
        self._anchor_xyz = tuple(float(x) for x in self.anchor)
        self._axis_xyz = tuple(float(x) for x in self.axis)
        self._lever_sq = self.contact_radius ** 2
        #: The payloads of the model and the one mounted (testbed/payloads.py).
        self.payloads = PayloadRack(m, d, ids.load_body, self.mgr, self.load_inertia)
        self.reset()

    def _tau_ext_terms_at_qpos0(self) -> tuple[tuple[int, float], ...]:
        """tau_ext = c . [force; torque] with the readings in the site frame.

        The sensor reads what the pad exerts on the link, minus the external load on the
        pad, so the external torque about the axis is -(a x p) . F - a . T in world
        terms; the site turns with the link, so c is the same at every angle.
        """
        d, ids = self.data, self.ids
        R = d.site_xmat[ids.contact_site].reshape(3, 3)  # site -> world
        p = d.site_xpos[ids.contact_site] - self.anchor
        c = np.concatenate([-(R.T @ np.cross(self.axis, p)), -(R.T @ self.axis)])
        adr = [ids.force_adr + k for k in range(3)] + [ids.torque_adr + k for k in range(3)]
        return tuple((a, float(ci)) for a, ci in zip(adr, c) if abs(ci) > 1e-12)

    # ---------------------------------------------------------------- set-up
    def actuator_energy(self, theta, theta_dot, theta_motor, theta_motor_dot) -> np.ndarray:
        """Physical energy of the actuator (rotor, spring, load), J; arrays or floats.

        Kinetic 1/2 qdot' M qdot with the constant 2x2 inertia of the two coaxial hinges,
        spring 1/2 k_s (theta_motor - theta)^2, gravity m g r (1 - cos theta) (1-DOF: the
        load's centre of mass turns in a vertical plane).  Mallet and probe are
        environment and not included.
        """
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
        remains is what the verdict's tolerance absorbs (measured: 1e-4 J).
        """
        M = self.actuator_inertia
        return 0.5 * M[1, 1] * np.asarray(theta_dot, float) ** 2 + self.mgr * (1.0 - np.cos(theta))

    def _refresh_inertia(self) -> None:
        """Load inertia and the 2x2 (motor, load) inertia, kg m^2, from the mass matrix.

        Constant for coaxial hinges; recomputed after :meth:`clamp` changes an armature.
        """
        mujoco.mj_forward(self.model, self.data)
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, M)  # mujoco 4: mjData.qM is gone
        pair = [self.ids.motor_dof, self.ids.load_dof]
        self.actuator_inertia = M[np.ix_(pair, pair)].copy()
        self.load_inertia = float(M[self.ids.load_dof, self.ids.load_dof])

    def reset(self, theta: float = 0.0, theta_motor: float | None = None, theta_dot: float = 0.0) -> None:
        """Home keyframe, load at ``theta`` (rad) moving at ``theta_dot`` (rad/s),
        with the payload of ``payloads.mode`` mounted.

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
        d.qpos[ids.load_qpos] = theta
        if theta_motor is None:
            theta_motor = theta + self.payloads.mgr() * math.sin(theta) / self.k_spring
        d.qpos[ids.motor_qpos] = theta_motor
        d.qvel[ids.load_dof] = d.qvel[ids.motor_dof] = theta_dot
        self.park_mallet()
        d.eq_active[ids.probe_eq] = 0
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
        angles ``theta`` (rad, a sequence of n): a probe schedule's targets at once."""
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
        """Launch the mallet at the striker from ``side`` (+1: pushes towards +theta)."""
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
        dofs = {"motor": self.ids.motor_dof, "load": self.ids.load_dof}
        if joint not in dofs:
            raise ValueError(f"can clamp 'motor' or 'load', not {joint!r}")
        dof = dofs[joint]
        self.model.dof_armature[dof] = 1e9 if clamped else self._armature0[dof]
        # mujoco 4 caches the constant part of the mass matrix (dof_M0): recompute it
        mujoco.mj_setConst(self.model, self.data)
        self._refresh_inertia()

    @property
    def theta_limits(self) -> tuple[float, float]:
        """Joint limits of the load, rad (the range the state can reach)."""
        j = self.model.dof_jntid[self.ids.load_dof]
        lo, hi = self.model.jnt_range[j]
        return (float(lo), float(hi)) if self.model.jnt_limited[j] else (-math.pi, math.pi)

    # -------------------------------------------------------------- readouts
    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self.data.time)

    def theta(self) -> float:
        """Load angle, rad (0 hanging down, positive counter-clockwise from the front)."""
        return float(self.data.qpos[self.ids.load_qpos])

    def theta_dot(self) -> float:
        """Load angular velocity, rad/s."""
        return float(self.data.qvel[self.ids.load_dof])

    def theta_motor(self) -> float:
        """Motor (rotor) angle, rad, same convention as theta."""
        return float(self.data.qpos[self.ids.motor_qpos])

    def spring_torque(self) -> float:
        """True spring torque on the load, k_s (theta_motor - theta), N m."""
        return self.k_spring * (self.theta_motor() - self.theta())

    def tau_ext(self) -> float:
        """Ground-truth external torque about the axis from the contact-site sensor, N m.

        Valid after ``mj_forward``/``mj_step`` (sensors are computed there).
        """
        sd = self.data.sensordata
        return sum(c * sd[a] for a, c in self.tau_ext_terms)

    def gravity_torque(self, theta: float | np.ndarray) -> float | np.ndarray:
        """Gravity torque on the load, -m g r sin(theta), N m."""
        return -self.mgr * np.sin(theta)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when clean)."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out
