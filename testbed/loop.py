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

import math
import operator
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import mujoco
import numpy as np

from .chain import gravity_loads_for
from .environment import Environment, environment
from .payloads import PayloadSchedule
from .perturbation import HandPerturbation, MalletThrow, ProbeDrive, Wall
from .rig import Rig
from .sensors import lowpass_coefficient
from .tip_hand import TipHand
from .tip_probe import TipProbe
from .torque_loop import TorqueLoop

__all__ = ["Controller", "Trajectory", "SimulationError", "PhysicsError", "run", "compute_n_steps", "CHANNELS"]


class Controller(Protocol):
    """Anything that maps (t s, theta rad, theta_dot rad/s) to tau_des (N m on the load);
    on an n-joint rig theta, theta_dot and tau_des have shape (n,)."""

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

    On an n-joint rig (``meta["n_joints"]``) every per-joint channel has shape (N, n),
    column k joint k + 1; tau_wall and probe_theta stay (N,), and ``f_hand`` (N, 3) is a
    tip hand's world force on the pad (N) with ``tau_hand`` = J(q)^T f per joint.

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
    f_hand: np.ndarray | None = None

    @property
    def n_joints(self) -> int:
        """Number of joints of the rig that ran (per-joint channels are (N, n) for n > 1)."""
        return int(self.meta.get("n_joints", 1))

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
        theta_init=0.0, theta_dot_init=0.0, hand: HandPerturbation | TipHand | None = None,
        mallet: Sequence[MalletThrow] = (), probe: ProbeDrive | TipProbe | None = None, wall: Wall | None = None,
        payloads: PayloadSchedule | None = None, progress: Callable[[float], None] | None = None,
        control_dt: float | None = None) -> Trajectory:
    """Run ``controller`` on the rig for ``duration`` s from ``theta_init`` rad, ``theta_dot_init`` rad/s.

    The motor starts where its spring holds gravity and turns with the load, so the
    spring is unloaded dynamically.  A controller with an ``observe_port(tau_meas,
    tau_ext, tau_des)`` method gets, before each call, the measured spring torque,
    the contact-site sensor's reading over the previous control step (its mean over
    the physics steps of that step) and the previous command (N m).  On an n-joint rig
    the start values take n numbers (or one) and every per-joint argument is (n,).

    Parameters
    ----------
    hand : a simulated hand pushing the contact site (ground truth in ``tau_hand``); a
        ``TipHand`` pushes with a world force (any n; the only hand for n > 1).
    mallet : strikes, in any order.
    probe : a probe pinned to the contact site, driven along ``probe.theta``
        (one angle per control step; must have at least ``duration / dt`` entries);
        on any rig a ``TipProbe``, driven through (x, z) world points (m) per step.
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
    # one draw per joint and step, joints fastest (n = 1: the 1-DOF rig's draw); floats index fast
    noise = rig.config.sensors.torque_noise(n * rig.n, np.random.default_rng(seed)).tolist()
    if payloads is not None:
        rig.payloads.configure(payloads.masses)
        rig.payloads.mode = payloads.initial
    env = environment(rig, n, n_sub, hand, mallet, probe, wall, payloads)
    rig.reset(theta_init, theta_dot=theta_dot_init)
    if probe is not None:
        _couple_probe(rig, env, probe)
    mujoco.mj_forward(rig.model, rig.data)
    rows, mallet_pos, hand_log = _loop(rig, controller, n, n_sub, noise, env, progress)
    meta = dict(seed=int(seed), theta_init=_meta_value(rig, theta_init), theta_dot_init=_meta_value(rig, theta_dot_init),
                payload_masses_kg=list(rig.payloads.masses))
    trajectory = _trajectory(rig, rows, mallet_pos, env, dt, meta, hand_log)
    if progress is not None:
        progress(1.0)
    return trajectory


def _couple_probe(rig: Rig, env: Environment, probe: ProbeDrive | TipProbe) -> None:
    """The probe at its first target, coupled to the pad."""
    if isinstance(probe, TipProbe):
        env.place_probe(0)
    else:
        rig.place_probe(float(probe.theta[0]))
    rig.data.eq_active[rig.ids.probe_eq] = 1


def _meta_value(rig: Rig, value):
    """A per-joint start value for the meta: a float for n = 1, a list of n floats."""
    return float(value) if rig.n == 1 else [float(x) for x in np.broadcast_to(np.asarray(value, float), (rig.n,))]


def _check_schedules(n: int, probe, wall, theta_dot_init) -> None:
    """ValueError unless the probe and wall schedules cover the run's ``n`` steps and
    the initial speed is finite."""
    steps = None if probe is None else len(probe) if isinstance(probe, TipProbe) else len(probe.theta)
    if steps is not None and steps < n:
        raise ValueError(f"probe trajectory has {steps} steps, the run needs {n}")
    if wall is not None and len(wall.theta) < n:
        raise ValueError(f"wall trajectory has {len(wall.theta)} steps, the run needs {n}")
    if not np.all(np.isfinite(theta_dot_init)):
        raise ValueError(f"theta_dot_init must be finite, got {theta_dot_init!r}")


# ---------------------------------------------------------------- the loop
def _plant(rig: Rig, push, n_sub: int, moments: list, f_hand: list | None) -> Callable:
    """One control step of physics: ``n_sub`` mj_steps under the held command, each with
    every load joint's friction level and the environment's push set from the state
    before it.  Per-joint values are lists of n floats.

    Returns (friction levels, tau_wall) of the first physics step, the contact-site
    torques (N m) averaged over all of them, and a tip hand's J(q)^T f of the first
    (None without one).
    """
    m, d = rig.model, rig.data
    qpos, qvel, sensordata, frictionloss = d.qpos, d.qvel, d.sensordata, m.dof_frictionloss
    J = range(rig.n)
    load_q, load_v = [j.load_qpos for j in rig.joints], [j.load_dof for j in rig.joints]
    laws = rig.frictions
    base, load_gain = [law.c0 for law in laws], [law.c1 for law in laws]
    static_excess, per_v_stribeck = [law.static_ratio - 1.0 for law in laws], [1.0 / law.v_stribeck for law in laws]
    # the last joint's tau_ext from constant coefficients (the pad is rigid on its link);
    # the joints before it see the pad through a lever that moves: from the pose (n > 1)
    (adr0, coef0), rest = rig.tau_ext_terms[0], rig.tau_ext_terms[1:]
    (adr1, coef1), more = (rest[0], rest[1:]) if rest else ((adr0, 0.0), ())
    moving_levers, read = rig.n > 1, rig.moment_reader()
    sin, exp, mj_step = math.sin, math.exp, mujoco.mj_step
    gravity_loads = gravity_loads_for(rig.n)

    def physics_step(k: int, i: int, q: list, q_dot: list) -> tuple:
        # LoadFriction.level per joint, inlined (a method call per step costs a few % of the
        # rate), its gravity load |tau_g,k| from the chain's moments (testbed.chain)
        loads, levels = gravity_loads(moments, q, sin), []
        for j in J:
            v = q_dot[j] * per_v_stribeck[j]
            level = (base[j] + load_gain[j] * abs(loads[j])) * (1.0 + static_excess[j] * exp(-v * v))
            frictionloss[load_v[j]] = level
            levels.append(level)
        tau_wall = push(k, i, q, q_dot) if push is not None else 0.0
        mj_step(m, d)
        last = sensordata.item(adr0) * coef0 + sensordata.item(adr1) * coef1
        for adr, coef in more:
            last += sensordata.item(adr) * coef
        tau_ext, hand = [last], None
        if moving_levers or f_hand is not None:  # with the pose mj_step computed (the sensor's)
            ext, hand = read(f_hand[k] if f_hand is not None else None)
            if moving_levers:
                tau_ext = ext
                tau_ext[-1] = last
        return levels, tau_wall, tau_ext, hand
    if n_sub == 1:
        return physics_step

    def held_command(k: int, i: int, q: list, q_dot: list) -> tuple:
        levels, tau_wall, tau_ext, hand = physics_step(k, i, q, q_dot)
        for kk in range(k + 1, k + n_sub):
            more_ext = physics_step(kk, i, [qpos.item(a) for a in load_q], [qvel.item(a) for a in load_v])[2]
            tau_ext = [x + y for x, y in zip(tau_ext, more_ext)]
        return levels, tau_wall, [x / n_sub for x in tau_ext], hand
    return held_command


def _ports(n_joints: int) -> tuple[Callable, Callable]:
    """(pack, unpack) between the loop's per-joint lists and what a controller sees: the
    one float for n = 1, an array of shape (n,) for n > 1."""
    if n_joints == 1:
        return operator.itemgetter(0), (lambda x: [x])

    def unpack(x) -> list:
        a = np.asarray(x, dtype=float)
        if a.shape != (n_joints,):
            raise ValueError(f"the controller returned shape {a.shape}; this rig has {n_joints} joints: "
                             f"return tau_des of shape ({n_joints},)")
        return a.tolist()
    return np.array, unpack


def _loop(rig: Rig, controller: Controller, n: int, n_sub: int, noise: list, env: Environment,
          progress) -> tuple[list, np.ndarray, list | None]:
    """The control loop: sensors -> velocity estimate -> controller -> torque loops ->
    motors, then the environment hooks and the plant.  One row per control step."""
    d, cfg, J = rig.data, rig.config, range(rig.n)
    dt, qpos, qvel, ctrl = n_sub * rig.dt, d.qpos, d.qvel, d.ctrl
    load_q, motor_q = [j.load_qpos for j in rig.joints], [j.motor_qpos for j in rig.joints]
    load_v, motor_v = [j.load_dof for j in rig.joints], [j.motor_dof for j in rig.joints]
    motors, k_s = [j.motor_actuator for j in rig.joints], rig.k_springs
    count, per_count, rate = cfg.sensors.encoder_step, 1.0 / cfg.sensors.encoder_step, 1.0 / dt
    velocity_gain = lowpass_coefficient(cfg.sensors.velocity_cutoff_hz, dt)
    loops = [TorqueLoop(cfg.torque_loop, dt, tau_max) for tau_max in rig.tau_maxes]
    plant, floor = _plant(rig, env.push, n_sub, env.friction_moments, env.f_hand), math.floor
    place_probe, events, flying = env.place_probe, env.mallet_events, env.mallet_flying
    observe_port, (pack, unpack) = getattr(controller, "observe_port", None), _ports(rig.n)
    rows, mallet_pos, mallet_xpos = [None] * n, np.full((n, 3), np.nan), d.xpos[rig.ids.mallet_body]
    hand_log = [None] * n if env.f_hand is not None else None
    nj, item_q, item_v = rig.n, qpos.item, qvel.item
    theta_prev = [floor(item_q(a) * per_count + 0.5) * count for a in load_q]
    for j in J:
        loops[j].reset(k_s[j] * (floor(item_q(motor_q[j]) * per_count + 0.5) * count - theta_prev[j]))
    theta_dot_est, tau_ext, tau_des = [0.0] * nj, np.atleast_1d(rig.tau_ext()).tolist(), [0.0] * nj
    # per-joint values of the step, overwritten in place (every consumer copies: rows, pack)
    theta, theta_dot, theta_motor, theta_motor_dot, theta_meas, tau_meas, u = ([0.0] * nj for _ in range(7))
    report_every = _report_every(dt)
    for i in range(n):
        t, first = i * dt, i * nj
        for j in J:
            x = theta[j] = item_q(load_q[j])
            theta_dot[j], theta_motor_dot[j] = item_v(load_v[j]), item_v(motor_v[j])
            theta_motor[j] = item_q(motor_q[j])
            # sensors: quantised encoders, spring torque from their difference + noise
            theta_meas[j] = meas = floor(x * per_count + 0.5) * count
            tau_meas[j] = k_s[j] * (floor(theta_motor[j] * per_count + 0.5) * count - meas) + noise[first + j]
            theta_dot_est[j] += velocity_gain * ((meas - theta_prev[j]) * rate - theta_dot_est[j])
            theta_prev[j] = meas
        # control
        if observe_port is not None:
            observe_port(pack(tau_meas), pack(tau_ext), pack(tau_des))
        tau_des = unpack(controller(t, pack(theta_meas), pack(theta_dot_est)))
        for j in J:
            u[j] = uj = loops[j](tau_des[j], tau_meas[j])
            ctrl[motors[j]] = uj
        # environment, then physics
        if place_probe is not None:
            place_probe(i)
        if events is not None and events[i] is not None:
            events[i]()
        levels, tau_wall, tau_ext, hand = plant(i * n_sub, i, theta, theta_dot)
        if flying is not None and flying[i]:
            mallet_pos[i] = mallet_xpos  # after the step: the teleport is visible in xpos
        if hand_log is not None:
            hand_log[i] = hand
        rows[i] = (*theta, *theta_dot, *theta_motor, *theta_motor_dot, *theta_meas, *theta_dot_est,
                   *tau_meas, *tau_des, *u, *tau_ext, *levels, tau_wall)
        if i % report_every == 0:
            _check_step(rig, t, theta, i / n, progress)
    return rows, mallet_pos, hand_log


def _report_every(dt: float) -> int:
    """Control steps between checks: about one simulated second."""
    return max(1, round(1.0 / dt))


def _check_step(rig: Rig, t: float, theta: list, done: float, progress) -> None:
    """About once a simulated second: divergence, MuJoCo warnings, progress."""
    if not all(map(math.isfinite, theta)):
        shown = theta[0] if len(theta) == 1 else theta
        raise SimulationError(f"simulation diverged at t = {t:.3f} s (theta = {shown})")
    _check_warnings(rig, max(0.0, t - 1.0), t)
    if progress is not None:
        progress(done)


#: The loop's row, in order, each channel n wide but tau_wall; tau_spring, tau_hand and
#: probe_theta are filled in after.
_ROW = ("theta", "theta_dot", "theta_motor", "theta_motor_dot", "theta_meas", "theta_dot_meas",
        "tau_meas", "tau_des", "u", "tau_ext", "friction_level", "tau_wall")
_STATE = 10  # the first 10 channels must stay finite


def _trajectory(rig: Rig, rows: list, mallet_pos: np.ndarray, env: Environment, dt: float,
                run_meta: dict, hand_log: list | None) -> Trajectory:
    """Checks the finished run and freezes it into a :class:`Trajectory`."""
    n, nj = len(rows), rig.n
    log = np.array(rows, dtype=float).reshape(n, (len(_ROW) - 1) * nj + 1)
    finite = np.all(np.isfinite(log[:, :_STATE * nj]), axis=1)
    if not np.all(finite):
        raise SimulationError(f"simulation diverged at t = {int(np.argmax(~finite)) * dt:.3f} s")
    _check_warnings(rig, max(0.0, (n - _report_every(dt)) * dt), n * dt)
    cols = {name: (log[:, c * nj] if nj == 1 else log[:, c * nj:(c + 1) * nj]).copy()
            for c, name in enumerate(_ROW[:-1])}
    cols["tau_wall"] = log[:, -1].copy()
    cols["tau_spring"] = rig.k_spring * (cols["theta_motor"] - cols["theta"])
    if hand_log is not None:  # a tip hand: J(q)^T f per joint, and its force
        cols["tau_hand"] = np.array(hand_log, dtype=float).reshape(n, nj)
        cols["f_hand"] = np.array(env.f_hand, dtype=float)[::len(env.f_hand) // n][:n]
        if nj == 1:
            cols["tau_hand"] = cols["tau_hand"][:, 0].copy()
    else:
        cols["tau_hand"] = env.tau_hand.copy()
    cols["probe_theta"] = env.probe_theta.copy()
    cols["t"] = np.arange(n) * dt
    cols["mallet_pos"] = mallet_pos
    cols["mode"] = env.mode.copy()
    for a in cols.values():
        a.flags.writeable = False
    plain = (lambda x: x) if nj == 1 else (lambda x: np.asarray(x).tolist())
    meta = dict(dt=dt, physics_dt=rig.dt, k_spring=plain(rig.k_spring), mgr=plain(rig.mgr),
                load_inertia=plain(rig.load_inertia), contact_radius=plain(rig.contact_radius), **run_meta,
                warnings=rig.warnings(), model_path=rig.model_path)
    if nj > 1:  # absent for n = 1, so the actuator's results stay as they were
        meta["n_joints"] = nj
    return Trajectory(meta=meta, **cols)
