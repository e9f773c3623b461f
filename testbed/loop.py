"""One loop that owns the control and physics rates, and its immutable result.

Per control step (1 kHz, one physics step each, as on the real rig):
  sensors -> velocity estimate -> controller -> SEA torque loop -> motor;
  load friction level, hand force, probe and mallet updates -> mj_step -> log.
Everything random (torque-sensor noise) is drawn before the loop from the seed, so
the same inputs give the same trajectory bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import mujoco
import numpy as np

from .perturbation import HandPerturbation, MalletThrow, ProbeDrive, Wall
from .rig import Rig
from .sensors import lowpass_coefficient
from .torque_loop import TorqueLoop

__all__ = ["Controller", "Trajectory", "SimulationError", "PhysicsError", "run", "CHANNELS"]


class Controller(Protocol):
    """Anything that maps (t s, theta rad, theta_dot rad/s) to tau_des (N m on the load)."""

    def __call__(self, t: float, theta: float, theta_dot: float) -> float: ...


class SimulationError(RuntimeError):
    """The simulation diverged (non-finite state)."""


class PhysicsError(SimulationError):
    """MuJoCo raised a warning (as dm_control does: a warned step is not physics).

    MuJoCo answers a bad state or control (NaN, huge accelerations) with a warning and
    often a silent reset of the state; a run that goes on after one is not a result.
    """


def _check_warnings(rig: Rig, since: float, until: float) -> None:
    found = rig.warnings()
    if found:
        names = ", ".join(f"{k} x{v}" for k, v in found.items())
        raise PhysicsError(f"MuJoCo warning {names} between t = {since:.3f} and {until:.3f} s: the run is "
                           "not physics (a NaN or runaway command, or gains the timestep cannot integrate); "
                           "check the controller's output and gains")


#: Logged channels, in column order, with units.
CHANNELS = (
    ("theta", "rad"), ("theta_dot", "rad/s"), ("theta_motor", "rad"), ("theta_motor_dot", "rad/s"),
    ("theta_meas", "rad"), ("theta_dot_meas", "rad/s"), ("tau_spring", "N m"), ("tau_meas", "N m"),
    ("tau_des", "N m"), ("u", "N m"), ("tau_ext", "N m"), ("tau_hand", "N m"),
    ("friction_level", "N m"), ("probe_theta", "rad"), ("tau_wall", "N m"),
)


@dataclass(frozen=True)
class Trajectory:
    """A run of the rig at the control rate; arrays are read-only, time at each step's start.

    theta, theta_dot, theta_motor, theta_motor_dot, tau_spring : true state, rad, rad/s, N m
    theta_meas, theta_dot_meas, tau_meas : what the controller saw (encoders, filtered
        difference, spring-torque sensor)
    tau_des : controller output (N m); u : motor torque command after the torque loop (N m)
    tau_ext : ground-truth external torque from the contact-site sensor (N m)
    tau_hand : torque the simulated hand applied (N m)
    tau_wall : torque the wall environment applied (N m), 0 without a wall
    friction_level : the load's dry-friction bound at that step (N m)
    probe_theta : the probe's angle when coupled, NaN otherwise (rad)
    mallet_pos : (n, 3) world position of the mallet head in flight, NaN when parked (m)
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_motor: np.ndarray
    theta_motor_dot: np.ndarray
    theta_meas: np.ndarray
    theta_dot_meas: np.ndarray
    tau_spring: np.ndarray
    tau_meas: np.ndarray
    tau_des: np.ndarray
    u: np.ndarray
    tau_ext: np.ndarray
    tau_hand: np.ndarray
    friction_level: np.ndarray
    probe_theta: np.ndarray
    tau_wall: np.ndarray
    mallet_pos: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        return float(self.meta["dt"])

    def __len__(self) -> int:
        return len(self.t)


def run(rig: Rig, controller: Controller, duration: float, *, seed: int = 0,
        theta0: float = 0.0, theta_dot0: float = 0.0, hand: HandPerturbation | None = None,
        mallet: Sequence[MalletThrow] = (), probe: ProbeDrive | None = None, wall: Wall | None = None,
        progress: Callable[[float], None] | None = None) -> Trajectory:
    """Run ``controller`` on the rig for ``duration`` s from ``theta0`` rad, ``theta_dot0`` rad/s.

    The motor starts where its spring holds gravity and turns with the load, so the
    spring is unloaded dynamically.  A controller with an ``observe_port(tau_meas,
    tau_ext, tau_des)`` method gets, before each call, the measured spring torque,
    the contact-site sensor's reading over the previous step and the previous
    command (N m).

    Parameters
    ----------
    hand : a simulated hand pushing the contact site (ground truth in ``tau_hand``).
    mallet : strikes, in any order.
    probe : a probe pinned to the contact site, driven along ``probe.theta``
        (one angle per control step; must have at least ``duration / dt`` entries).
    wall : a one-sided spring-damper wall at the contact site (``Wall``), one angle
        per control step (NaN: absent); at least ``duration / dt`` entries.
    progress : called with the completed fraction about every simulated second.
    seed : seeds the torque-sensor noise.
    """
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    m, d, ids = rig.model, rig.data, rig.ids
    dt = rig.dt
    n = int(round(duration / dt))
    cfg = rig.config
    rng = np.random.default_rng(seed)
    noise = cfg.sensors.torque_noise(n, rng).tolist()  # Python floats: faster to index
    t_grid = np.arange(n) * dt
    hand_tau = (hand.torque(t_grid) if hand is not None else np.zeros(n)).tolist()
    if probe is not None and len(probe.theta) < n:
        raise ValueError(f"probe trajectory has {len(probe.theta)} steps, the run needs {n}")
    if wall is not None and len(wall.theta) < n:
        raise ValueError(f"wall trajectory has {len(wall.theta)} steps, the run needs {n}")
    if not math.isfinite(theta_dot0):
        raise ValueError(f"theta_dot0 must be finite, got {theta_dot0!r}")
    throws = sorted(mallet, key=lambda s: s.t)

    rig.reset(theta0, theta_dot=theta_dot0)
    if probe is not None:
        rig.place_probe(float(probe.theta[0]))
        d.eq_active[ids.probe_eq] = 1
    mujoco.mj_forward(m, d)

    # ---- constants and views resolved once, out of the hot loop
    qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
    xfrc = d.xfrc_applied.reshape(-1)
    sd = d.sensordata
    floss = m.dof_frictionloss
    lq, mq, ld, md, act = ids.load_qpos, ids.motor_qpos, ids.load_dof, ids.motor_dof, ids.motor_actuator
    fx, fy, fz = 6 * ids.pad_body, 6 * ids.pad_body + 1, 6 * ids.pad_body + 2
    ax, ay, az = (float(v) for v in rig.axis)
    anchor = rig.anchor
    xipos_pad = d.xipos[ids.pad_body]
    r2 = rig.contact_radius ** 2
    ext_terms = rig.tau_ext_terms
    (a0, c0), rest = ext_terms[0], ext_terms[1:]
    (a1, c1) = rest[0] if rest else (a0, 0.0)
    more = rest[1:]
    k = rig.k_spring
    q = cfg.sensors.encoder_step
    qinv = 1.0 / q
    rate = 1.0 / dt
    av = lowpass_coefficient(cfg.sensors.velocity_cutoff_hz, dt)
    fr = cfg.friction
    fc0, fc1, fmgr, fsr, fvs = fr.c0, fr.c1, fr.mgr, fr.static_ratio - 1.0, 1.0 / fr.v_stribeck
    loop = TorqueLoop(cfg.torque_loop, dt, rig.tau_max)
    floor, sin, exp, cos = math.floor, math.sin, math.exp, math.cos
    mj_step = mujoco.mj_step
    mocap = d.mocap_pos
    pm = ids.probe_mocap
    probe_th = probe.theta.tolist() if probe is not None else None
    lever0 = rig.model.body_pos[ids.pad_body].copy()
    xpos_mallet = d.xpos[ids.mallet_body]
    next_throw = 0
    park_at = math.inf
    mallet_log = np.full((n, 3), np.nan)

    log = np.empty((n, len(CHANNELS)))
    th_meas = floor(qpos[lq] * qinv + 0.5) * q
    thm_meas = floor(qpos[mq] * qinv + 0.5) * q
    th_prev = th_meas
    thd_f = 0.0
    loop.reset(k * (thm_meas - th_meas))
    report_every = max(1, int(round(1.0 / dt)))
    hand_on = hand is not None or wall is not None
    if wall is not None:
        wall_th = wall.theta[:n].tolist()
        wall_sd = wall.side[:n].tolist()
        # the wall's speed; 0 where it (re)appears, as in Wall.torque
        wall_v = np.diff(wall.theta[:n], prepend=wall.theta[0]) * rate
        wall_v[~np.isfinite(wall_v)] = 0.0
        wall_v = wall_v.tolist()
        wk, wb = float(wall.k), float(wall.b)
    observe_port = getattr(controller, "observe_port", None)
    tau_ext, tau_des = rig.tau_ext(), 0.0

    for i in range(n):
        t = i * dt
        th = qpos.item(lq)
        thd = qvel.item(ld)
        # --- sensors: quantised encoders, spring torque from their difference + noise
        th_meas = floor(th * qinv + 0.5) * q
        thm = qpos.item(mq)
        thm_meas = floor(thm * qinv + 0.5) * q
        tau_meas = k * (thm_meas - th_meas) + noise[i]
        thd_f += av * ((th_meas - th_prev) * rate - thd_f)
        th_prev = th_meas
        # --- control
        if observe_port is not None:
            observe_port(tau_meas, tau_ext, tau_des)
        tau_des = controller(t, th_meas, thd_f)
        u = loop(tau_des, tau_meas)
        ctrl[act] = u
        # --- plant parts MuJoCo cannot express: position/velocity-dependent dry friction
        # (LoadFriction.level inlined: a method call here costs 5 % of the step rate)
        v = thd * fvs
        fl = (fc0 + fc1 * abs(fmgr * sin(th))) * (1.0 + fsr * exp(-v * v))
        floss[ld] = fl
        # --- environment
        if hand_on:
            th_tau = hand_tau[i]
            tw_tau = 0.0
            if wall is not None:
                ws = wall_sd[i]
                if ws != 0.0:  # Wall.torque inlined
                    pen = ws * (th - wall_th[i])
                    if pen > 0.0:
                        f_w = wk * pen + wb * ws * (thd - wall_v[i])
                        if f_w > 0.0:
                            tw_tau = -ws * f_w
            tot = th_tau + tw_tau
            if tot != 0.0:
                # force perpendicular to the lever, |F| = tau / r, at the pad's COM
                px, py, pz = xipos_pad[0] - anchor[0], xipos_pad[1] - anchor[1], xipos_pad[2] - anchor[2]
                s = tot / r2
                xfrc[fx] = s * (ay * pz - az * py)
                xfrc[fy] = s * (az * px - ax * pz)
                xfrc[fz] = s * (ax * py - ay * px)
            else:
                xfrc[fx] = xfrc[fy] = xfrc[fz] = 0.0
        else:
            th_tau = tw_tau = 0.0
        if probe_th is not None:
            pt = probe_th[i]
            c, s_ = cos(pt), sin(pt)
            # Rodrigues rotation of the reference lever about the axis
            dotv = ax * lever0[0] + ay * lever0[1] + az * lever0[2]
            mocap[pm, 0] = anchor[0] + lever0[0] * c + (ay * lever0[2] - az * lever0[1]) * s_ + ax * dotv * (1 - c)
            mocap[pm, 1] = anchor[1] + lever0[1] * c + (az * lever0[0] - ax * lever0[2]) * s_ + ay * dotv * (1 - c)
            mocap[pm, 2] = anchor[2] + lever0[2] * c + (ax * lever0[1] - ay * lever0[0]) * s_ + az * dotv * (1 - c)
        else:
            pt = math.nan
        if next_throw < len(throws) and t >= throws[next_throw].t:
            s_thr = throws[next_throw]
            rig.throw_mallet(s_thr.speed, s_thr.side, s_thr.standoff)
            park_at = t + s_thr.flight
            next_throw += 1
        elif t >= park_at:
            rig.park_mallet()
            park_at = math.inf
        thmd = qvel.item(md)

        mj_step(m, d)

        tau_ext = sd.item(a0) * c0 + sd.item(a1) * c1
        for a_, c_ in more:
            tau_ext += sd.item(a_) * c_
        if park_at != math.inf:
            mallet_log[i] = xpos_mallet  # after the step: the teleport is visible in xpos
        log[i] = (th, thd, thm, thmd, th_meas, thd_f, k * (thm - th), tau_meas, tau_des, u,
                  tau_ext, th_tau, fl, pt, tw_tau)
        if i % report_every == 0:
            if not math.isfinite(th):
                raise SimulationError(f"simulation diverged at t = {t:.3f} s (theta = {th})")
            _check_warnings(rig, max(0.0, t - 1.0), t)
            if progress is not None:
                progress(i / n)
    if not np.all(np.isfinite(log[:, :11])):
        bad = int(np.argmax(~np.all(np.isfinite(log[:, :11]), axis=1)))
        raise SimulationError(f"simulation diverged at t = {bad * dt:.3f} s")
    _check_warnings(rig, max(0.0, (n - report_every) * dt), n * dt)
    if progress is not None:
        progress(1.0)

    cols = {name: log[:, j].copy() for j, (name, _) in enumerate(CHANNELS)}
    cols["t"] = t_grid
    cols["mallet_pos"] = mallet_log
    for a in cols.values():
        a.flags.writeable = False
    meta = dict(dt=dt, k_spring=k, mgr=rig.mgr, load_inertia=rig.load_inertia,
                contact_radius=rig.contact_radius, seed=int(seed), theta0=float(theta0),
                theta_dot0=float(theta_dot0),
                warnings=rig.warnings(), model_path=rig.model_path)
    return Trajectory(meta=meta, **cols)
