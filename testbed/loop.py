"""One loop that owns the control and physics rates, and its immutable result.

Per control step (by default 1 kHz with one physics step each, as on the real rig;
``control_dt`` makes it a whole number of physics steps):
  sensors -> velocity estimate -> controller -> SEA torque loop -> motor;
  probe and mallet hooks; then per physics step: load friction level, hand and wall
  push (hooks) -> mj_step; one log row.
The environment's hooks get their data precomputed per step (the hand's torque, the
wall's schedule, the probe's targets, the mallet's events), so the loop only indexes.
Everything random (torque-sensor noise) is drawn before the loop from the seed, so
the same inputs give the same trajectory bit for bit.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import mujoco
import numpy as np

from .payloads import PayloadSchedule
from .perturbation import HandPerturbation, MalletThrow, ProbeDrive, Wall
from .rig import Rig
from .sensors import lowpass_coefficient
from .torque_loop import TorqueLoop

__all__ = ["Controller", "Trajectory", "SimulationError", "PhysicsError", "run", "compute_n_steps", "CHANNELS"]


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

    With a control period of several physics steps (``run``'s ``control_dt``), the
    state and the plant channels (tau_hand, tau_wall, friction_level) are those at the
    control step's start and ``tau_ext`` is the sensor's mean over its physics steps,
    so that ``sum(tau_ext) * dt`` stays the torque impulse.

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
    mode : payload mode mounted during each step (int, index into ``meta["payload_masses_kg"]``;
        all 0 in a run without a payload schedule)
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
    mode: np.ndarray | None = None

    @property
    def dt(self) -> float:
        """Control period, s (``meta["physics_dt"]``: the model's timestep)."""
        return float(self.meta["dt"])

    def __len__(self) -> int:
        return len(self.t)


def compute_n_steps(control_dt: float, physics_dt: float) -> int:
    """Physics steps per control step: ``control_dt / physics_dt`` as a whole number.

    As dm_control's ``compute_n_steps``: a ValueError names both periods (s) unless
    ``control_dt`` is a positive whole multiple of ``physics_dt`` within 1e-9 relative.
    """
    if not (isinstance(control_dt, (int, float)) and math.isfinite(control_dt) and control_dt > 0):
        raise ValueError(f"control_dt must be a positive number of seconds, got {control_dt!r}")
    ratio = control_dt / physics_dt
    n_sub = round(ratio)
    if n_sub < 1 or abs(ratio - n_sub) > 1e-9 * ratio:
        raise ValueError(f"control_dt = {control_dt!r} s is not a whole multiple of the physics timestep "
                         f"{physics_dt!r} s (the model's option timestep): use a multiple such as "
                         f"{max(1, n_sub) * physics_dt!r} s, or change the model's timestep")
    return n_sub


def run(rig: Rig, controller: Controller, duration: float, *, seed: int = 0,
        theta_init: float = 0.0, theta_dot_init: float = 0.0, hand: HandPerturbation | None = None,
        mallet: Sequence[MalletThrow] = (), probe: ProbeDrive | None = None, wall: Wall | None = None,
        payloads: PayloadSchedule | None = None, progress: Callable[[float], None] | None = None,
        control_dt: float | None = None) -> Trajectory:
    """Run ``controller`` on the rig for ``duration`` s from ``theta_init`` rad, ``theta_dot_init`` rad/s.

    The motor starts where its spring holds gravity and turns with the load, so the
    spring is unloaded dynamically.  A controller with an ``observe_port(tau_meas,
    tau_ext, tau_des)`` method gets, before each call, the measured spring torque,
    the contact-site sensor's reading over the previous control step (its mean over
    the physics steps of that step) and the previous command (N m).

    Parameters
    ----------
    hand : a simulated hand pushing the contact site (ground truth in ``tau_hand``).
    mallet : strikes, in any order.
    probe : a probe pinned to the contact site, driven along ``probe.theta``
        (one angle per control step; must have at least ``duration / dt`` entries).
    wall : a one-sided spring-damper wall at the contact site (``Wall``), one angle
        per control step (NaN: absent); at least ``duration / dt`` entries.
    payloads : payload changes (``testbed.payloads``): the masses are set, the initial
        mode mounted before the start and each change made at the first control step
        at or after its time; ground truth in ``Trajectory.mode``.  The load's dry
        friction follows the mounted payload's weight (its law's m g r term).  Without
        one, the rig's current payload setting is used and left as it is.
    progress : called with the completed fraction about every simulated second.
    seed : seeds the torque-sensor noise.
    control_dt : the control period (s), a whole multiple of the model's timestep
        (default: the timestep).  Sensors, controller and torque loop run once per
        control period and the command is held over its physics steps; the load's
        friction level, the hand and the wall follow every physics step.  The result
        is logged at the control rate (``Trajectory.dt`` = ``control_dt``).
    """
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    n_sub = compute_n_steps(rig.dt if control_dt is None else control_dt, rig.dt)
    dt = n_sub * rig.dt
    n = int(round(duration / dt))
    _check_schedules(n, probe, wall, theta_dot_init)
    noise = rig.config.sensors.torque_noise(n, np.random.default_rng(seed)).tolist()  # floats index fast
    if payloads is not None:
        rig.payloads.configure(payloads.masses)
        rig.payloads.mode = payloads.initial
    env = _environment(rig, n, n_sub, hand, mallet, probe, wall, payloads)

    rig.reset(theta_init, theta_dot=theta_dot_init)
    if probe is not None:
        rig.place_probe(float(probe.theta[0]))
        rig.data.eq_active[rig.ids.probe_eq] = 1
    mujoco.mj_forward(rig.model, rig.data)
    rows, mallet_pos = _loop(rig, controller, n, n_sub, noise, env, progress)
    meta = dict(seed=int(seed), theta_init=float(theta_init), theta_dot_init=float(theta_dot_init),
                payload_masses_kg=list(rig.payloads.masses))
    trajectory = _trajectory(rig, rows, mallet_pos, env, dt, meta)
    if progress is not None:
        progress(1.0)
    return trajectory


def _check_schedules(n: int, probe, wall, theta_dot_init: float) -> None:
    """ValueError unless the probe and wall schedules cover the run's ``n`` steps and
    the initial speed is finite."""
    if probe is not None and len(probe.theta) < n:
        raise ValueError(f"probe trajectory has {len(probe.theta)} steps, the run needs {n}")
    if wall is not None and len(wall.theta) < n:
        raise ValueError(f"wall trajectory has {len(wall.theta)} steps, the run needs {n}")
    if not math.isfinite(theta_dot_init):
        raise ValueError(f"theta_dot_init must be finite, got {theta_dot_init!r}")


# ---------------------------------------------------------------- environment hooks
@dataclass(frozen=True)
class _Environment:
    """What acts on the rig besides its motor, as hooks the loop calls with their data
    precomputed per step; a hook is None where the run has no such source."""

    push: Callable[[int, int, float, float], float] | None  # (physics step, control step, theta, theta_dot) -> tau_wall
    place_probe: Callable[[int], None] | None  # control step -> probe moved
    mallet_events: list | None  # per control step: a throw or a park (callables) or None
    mallet_flying: list | None  # per control step: the mallet is out after it
    tau_hand: np.ndarray  # N m per control step (the first physics step's)
    probe_theta: np.ndarray  # rad per control step, NaN without a probe
    mode: np.ndarray  # payload mode per control step
    friction_mgr: list  # [N m]: the friction law's m g r now (a payload change sets it)


def _environment(rig: Rig, n: int, n_sub: int, hand, mallet, probe, wall, payloads=None) -> _Environment:
    t_physics = np.arange(n * n_sub) * rig.dt
    hand_tau = hand.torque(t_physics) if hand is not None else np.zeros(n * n_sub)
    wall_torque = _wall_hook(wall, n, n_sub * rig.dt) if wall is not None else None
    push = _pad_hook(rig, hand_tau.tolist(), wall_torque) if hand is not None or wall is not None else None
    events, flying = _mallet_schedule(rig, mallet, n, n_sub * rig.dt)
    rack = rig.payloads
    friction_mgr = [rig.config.friction.mgr + rack.added_mgr()]
    if payloads is not None:
        mode = payloads.mode_at(np.arange(n) * (n_sub * rig.dt))
        events = _payload_events(rig, mode, friction_mgr, events)
    else:
        mode = np.full(n, rack.mode, dtype=np.int64)
    return _Environment(push=push, place_probe=_probe_hook(rig, probe, n) if probe is not None else None,
                        mallet_events=events, mallet_flying=flying, tau_hand=hand_tau[::n_sub][:n],
                        probe_theta=probe.theta[:n].astype(float) if probe is not None else np.full(n, np.nan),
                        mode=mode, friction_mgr=friction_mgr)


def _payload_events(rig: Rig, mode: np.ndarray, friction_mgr: list, events: list | None) -> list | None:
    """The mallet's per-step events with a payload change added where ``mode`` changes
    (both at one step: the mallet's first); the change also sets the friction's m g r."""
    changes = np.flatnonzero(np.diff(mode)) + 1
    if len(changes) == 0:
        return events
    events = list(events) if events is not None else [None] * len(mode)
    rack, link_mgr = rig.payloads, rig.config.friction.mgr

    def change(k: int, before) -> None:
        if before is not None:
            before()
        rack.select(k)
        friction_mgr[0] = link_mgr + rack.added_mgr(k)
    for i in changes.tolist():
        events[i] = functools.partial(change, int(mode[i]), events[i])
    return events


def _wall_hook(wall: Wall, n: int, dt: float) -> Callable[[int, float, float], float]:
    """Wall.torque at control step i as a closure over per-step lists (the same law)."""
    wall_theta, wall_side = wall.theta[:n].tolist(), wall.side[:n].tolist()
    # the wall's speed (rad/s); 0 where it (re)appears, as in Wall.torque
    speed = np.diff(wall.theta[:n], prepend=wall.theta[0]) * (1.0 / dt)
    speed[~np.isfinite(speed)] = 0.0
    speed = speed.tolist()
    stiffness, damping = float(wall.k), float(wall.b)

    def wall_torque(i: int, theta: float, theta_dot: float) -> float:
        side = wall_side[i]
        if side != 0.0:
            depth = side * (theta - wall_theta[i])
            if depth > 0.0:
                push = stiffness * depth + damping * side * (theta_dot - speed[i])
                if push > 0.0:
                    return -side * push
        return 0.0
    return wall_torque


def _pad_hook(rig: Rig, hand_tau: list, wall_torque) -> Callable[[int, int, float, float], float]:
    """Hand (per physics step k) and wall (per control step i) push the pad; returns tau_wall."""
    push_pad = rig.push_pad
    if wall_torque is None:
        def hand_push(k: int, i: int, theta: float, theta_dot: float) -> float:
            push_pad(hand_tau[k])
            return 0.0
        return hand_push

    def hand_and_wall_push(k: int, i: int, theta: float, theta_dot: float) -> float:
        tau_wall = wall_torque(i, theta, theta_dot)
        push_pad(hand_tau[k] + tau_wall)
        return tau_wall
    return hand_and_wall_push


def _probe_hook(rig: Rig, probe: ProbeDrive, n: int) -> Callable[[int], None]:
    """Moves the probe to its target of control step i (targets computed up front)."""
    targets = rig.contact_points(probe.theta[:n])
    mocap = rig.data.mocap_pos[rig.ids.probe_mocap]

    def place_probe(i: int) -> None:
        mocap[:] = targets[i]
    return place_probe


def _mallet_schedule(rig: Rig, mallet: Sequence[MalletThrow], n: int, dt: float):
    """Per control step: the throw or park due then (one per step, a late throw waits a
    step) and whether the mallet is in flight after it; (None, None) without throws."""
    throws = sorted(mallet, key=lambda s: s.t)
    if not throws:
        return None, None
    events, flying = [None] * n, [False] * n
    next_throw, park_at = 0, math.inf
    for i in range(n):
        t = i * dt
        if next_throw < len(throws) and t >= throws[next_throw].t:
            s = throws[next_throw]
            events[i] = functools.partial(rig.throw_mallet, s.speed, s.side, s.standoff)
            park_at = t + s.flight
            next_throw += 1
        elif t >= park_at:
            events[i] = rig.park_mallet
            park_at = math.inf
        flying[i] = park_at != math.inf
    return events, flying


# ---------------------------------------------------------------- the loop
def _plant(rig: Rig, push, n_sub: int, friction_mgr: list) -> Callable[[int, int, float, float], tuple[float, float, float]]:
    """One control step of physics: ``n_sub`` mj_steps under the held command, each with
    the load's friction level and the environment's push set from the state before it.

    Returns (friction level, tau_wall) of the first physics step and the contact-site
    torque (N m) averaged over all of them.
    """
    m, d = rig.model, rig.data
    qpos, qvel, sensordata, frictionloss = d.qpos, d.qvel, d.sensordata, m.dof_frictionloss
    load_q, load_v = rig.ids.load_qpos, rig.ids.load_dof
    law = rig.config.friction
    base, load_gain = law.c0, law.c1
    static_excess, per_v_stribeck = law.static_ratio - 1.0, 1.0 / law.v_stribeck
    (adr0, coef0), rest = rig.tau_ext_terms[0], rig.tau_ext_terms[1:]
    (adr1, coef1), more = (rest[0], rest[1:]) if rest else ((adr0, 0.0), ())
    sin, exp, mj_step = math.sin, math.exp, mujoco.mj_step

    def physics_step(k: int, i: int, theta: float, theta_dot: float) -> tuple[float, float, float]:
        # LoadFriction.level, inlined: a method call per step costs a few % of the rate
        v = theta_dot * per_v_stribeck
        level = (base + load_gain * abs(friction_mgr[0] * sin(theta))) * (1.0 + static_excess * exp(-v * v))
        frictionloss[load_v] = level
        tau_wall = push(k, i, theta, theta_dot) if push is not None else 0.0
        mj_step(m, d)
        tau_ext = sensordata.item(adr0) * coef0 + sensordata.item(adr1) * coef1
        for adr, coef in more:
            tau_ext += sensordata.item(adr) * coef
        return level, tau_wall, tau_ext
    if n_sub == 1:
        return physics_step

    def held_command(k: int, i: int, theta: float, theta_dot: float) -> tuple[float, float, float]:
        level, tau_wall, tau_ext = physics_step(k, i, theta, theta_dot)
        for kk in range(k + 1, k + n_sub):
            tau_ext += physics_step(kk, i, qpos.item(load_q), qvel.item(load_v))[2]
        return level, tau_wall, tau_ext / n_sub
    return held_command


def _loop(rig: Rig, controller: Controller, n: int, n_sub: int, noise: list, env: _Environment,
          progress) -> tuple[list, np.ndarray]:
    """The control loop: sensors -> velocity estimate -> controller -> torque loop ->
    motor, then the environment hooks and the plant.  One row per control step."""
    d, ids, cfg = rig.data, rig.ids, rig.config
    dt, qpos, qvel, ctrl = n_sub * rig.dt, d.qpos, d.qvel, d.ctrl
    load_q, motor_q, load_v, motor_v, motor = (ids.load_qpos, ids.motor_qpos, ids.load_dof,
                                               ids.motor_dof, ids.motor_actuator)
    k_s, count, per_count, rate = rig.k_spring, cfg.sensors.encoder_step, 1.0 / cfg.sensors.encoder_step, 1.0 / dt
    velocity_gain = lowpass_coefficient(cfg.sensors.velocity_cutoff_hz, dt)
    torque_loop = TorqueLoop(cfg.torque_loop, dt, rig.tau_max)
    plant, floor = _plant(rig, env.push, n_sub, env.friction_mgr), math.floor
    place_probe, events, flying = env.place_probe, env.mallet_events, env.mallet_flying
    observe_port = getattr(controller, "observe_port", None)
    rows, mallet_pos, mallet_xpos = [None] * n, np.full((n, 3), np.nan), d.xpos[ids.mallet_body]
    theta_prev = floor(qpos.item(load_q) * per_count + 0.5) * count
    torque_loop.reset(k_s * (floor(qpos.item(motor_q) * per_count + 0.5) * count - theta_prev))
    theta_dot_est, tau_ext, tau_des = 0.0, rig.tau_ext(), 0.0
    report_every = _report_every(dt)
    for i in range(n):
        t = i * dt
        theta, theta_dot = qpos.item(load_q), qvel.item(load_v)
        theta_motor, theta_motor_dot = qpos.item(motor_q), qvel.item(motor_v)
        # sensors: quantised encoders, spring torque from their difference + noise
        theta_meas = floor(theta * per_count + 0.5) * count
        tau_meas = k_s * (floor(theta_motor * per_count + 0.5) * count - theta_meas) + noise[i]
        theta_dot_est += velocity_gain * ((theta_meas - theta_prev) * rate - theta_dot_est)
        theta_prev = theta_meas
        # control
        if observe_port is not None:
            observe_port(tau_meas, tau_ext, tau_des)
        tau_des = controller(t, theta_meas, theta_dot_est)
        u = torque_loop(tau_des, tau_meas)
        ctrl[motor] = u
        # environment, then physics
        if place_probe is not None:
            place_probe(i)
        if events is not None and events[i] is not None:
            events[i]()
        level, tau_wall, tau_ext = plant(i * n_sub, i, theta, theta_dot)
        if flying is not None and flying[i]:
            mallet_pos[i] = mallet_xpos  # after the step: the teleport is visible in xpos
        rows[i] = (theta, theta_dot, theta_motor, theta_motor_dot, theta_meas, theta_dot_est,
                   tau_meas, tau_des, u, tau_ext, level, tau_wall)
        if i % report_every == 0:
            _check_step(rig, t, theta, i / n, progress)
    return rows, mallet_pos


def _report_every(dt: float) -> int:
    """Control steps between checks: about one simulated second."""
    return max(1, round(1.0 / dt))


def _check_step(rig: Rig, t: float, theta: float, done: float, progress) -> None:
    """About once a simulated second: divergence, MuJoCo warnings, progress."""
    if not math.isfinite(theta):
        raise SimulationError(f"simulation diverged at t = {t:.3f} s (theta = {theta})")
    _check_warnings(rig, max(0.0, t - 1.0), t)
    if progress is not None:
        progress(done)


#: The loop's row, in order; tau_spring, tau_hand and probe_theta are filled in after.
_ROW = ("theta", "theta_dot", "theta_motor", "theta_motor_dot", "theta_meas", "theta_dot_meas",
        "tau_meas", "tau_des", "u", "tau_ext", "friction_level", "tau_wall")
_STATE = 10  # the first 10 row entries must stay finite


def _trajectory(rig: Rig, rows: list, mallet_pos: np.ndarray, env: _Environment, dt: float,
                run_meta: dict) -> Trajectory:
    """Checks the finished run and freezes it into a :class:`Trajectory`."""
    n = len(rows)
    log = np.array(rows, dtype=float).reshape(n, len(_ROW))
    finite = np.all(np.isfinite(log[:, :_STATE]), axis=1)
    if not np.all(finite):
        raise SimulationError(f"simulation diverged at t = {int(np.argmax(~finite)) * dt:.3f} s")
    _check_warnings(rig, max(0.0, (n - _report_every(dt)) * dt), n * dt)
    cols = {name: log[:, j].copy() for j, name in enumerate(_ROW)}
    cols["tau_spring"] = rig.k_spring * (cols["theta_motor"] - cols["theta"])
    cols["tau_hand"] = env.tau_hand.copy()
    cols["probe_theta"] = env.probe_theta.copy()
    cols["t"] = np.arange(n) * dt
    cols["mallet_pos"] = mallet_pos
    cols["mode"] = env.mode.copy()
    for a in cols.values():
        a.flags.writeable = False
    meta = dict(dt=dt, physics_dt=rig.dt, k_spring=rig.k_spring, mgr=rig.mgr, load_inertia=rig.load_inertia,
                contact_radius=rig.contact_radius, **run_meta, warnings=rig.warnings(),
                model_path=rig.model_path)
    return Trajectory(meta=meta, **cols)
