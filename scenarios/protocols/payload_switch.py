"""The payload-switch run's parts (``scenarios.payload_switch``; docs/modes.md): the modes
learned in memory or loaded, the payload schedule, each feedforward of the comparison with
its estimator and tank, one zero-impedance run, the estimator's detection latency and
false switches, and the passivity over the whole run by the storage rule of the
experiment's module doc (a payload's compensation potential travels with it; a mount is
a port of its own)."""
from __future__ import annotations

import math

import numpy as np

import controllers  # lazy packages: scipy, the GPs and MuJoCo are imported when first used
import learning
import testbed

from ..identify import PAYLOAD_DURATION, PAYLOAD_PERIOD, IdentifyConfig, run_identify
from .impedance import DESIGN_INERTIA, TANK_CAPACITY, TANK_EFFICIENCY, TANK_SENSOR_BOUND, impedance, make_feedforward_for
from .passivity import REST_HOLD, REST_SPEED, TOL  # J: the passivity experiment's tolerance, one source

__all__ = ["MOUNT_RADIUS", "SWITCH_EVERY", "MIN_DWELL", "DETECTION_WINDOW", "SIN_VISIBLE", "ESTIMATOR_SIGMA",
           "learn_modes", "OracleFeedforward", "payload_schedule", "switch_feedforward", "switch_tank", "simulate_payload_switch",
           "detection_metrics", "switch_passivity", "longest_run"]

MOUNT_RADIUS = 0.10  # m: where the payloads sit on the link (models/actuator.xml)
SWITCH_EVERY = 9.0  # s between payload changes on average
MIN_DWELL = 6.0  # s
#: s: an estimator switch within this time after a true change is its detection; any
#: other is a false switch.
DETECTION_WINDOW = 2.0
#: |sin theta| above this at a change: the modes differ by >= 0.09 N m there (the
#: issue's latency target is for these switches).
SIN_VISIBLE = 0.3
#: N m: the estimator's emission sigma.  Its per-mode models are the rigid-body fits
#: (controllers.RigidBodyModel), which err alike; measured on the full run, seed 0:
#: sigma 0.03 / 0.05 / 0.08 N m gave 0.94 false switches per minute each and a median
#: (max) latency of 13 (17) / 17 (43) / 27 (93) ms; with the per-mode GPs as its models
#: it made 13-26 false switches per minute (docs/modes.md).
ESTIMATOR_SIGMA = 0.05


def learn_modes(config, progress):
    """Per-mode GPs (ordered by ascending m g r) and the pooled GP, with where they came from."""
    ident = run_identify(IdentifyConfig(seed=config.seed + 1, duration=PAYLOAD_DURATION,
                                        passes=round(PAYLOAD_DURATION / PAYLOAD_PERIOD), perturb=False,
                                        payloads=config.masses, model=config.model),
                         progress.stage("payload-switch: identification") if progress else None)
    ds = ident.dataset
    X = learning.make_features(ds, "augmented")
    pooled = (learning.GaussianProcess(feature_names=learning.FEATURE_SETS["augmented"]).fit(X, ds.tau)
              if "pooled" in config.feedforwards else None)
    if config.modes_index is not None:
        m = learning.load_mode_index(config.modes_index)
        return (list(m.gps), list(m.coefficients), pooled,
                dict(source=str(config.modes_index), gravity_gains_Nm=list(m.gravity_gains)))
    res = learning.classify_modes(ds, len(config.masses), seed=config.seed)
    if progress is not None:
        progress.note(f"payload-switch: modes learned, accuracy {res.accuracy:.3f}")
    return (list(res.gps), list(res.coefficients), pooled,
            dict(source=f"identify --payloads {','.join(f'{m:g}' for m in config.masses)} + classify --modes "
                        f"{len(config.masses)} (in memory)",
                 mode_accuracy=res.accuracy, gravity_gains_Nm=list(res.gravity_gains)))


class OracleFeedforward:
    """The per-mode feedforward of the mode the rig has on (ground truth: an upper
    bound for any estimator, not a controller a real rig could run)."""

    def __init__(self, feedforwards, rack) -> None:
        self.feedforwards, self.rack, self.name = feedforwards, rack, "oracle"
        self.has_residual = True
        self.potential = None

    def __call__(self, theta: float, theta_dot: float) -> float:
        return self.feedforwards[self.rack.mode](theta, theta_dot)

    def position_part(self, theta: float) -> float:
        return self.feedforwards[self.rack.mode].position_part(theta)


def payload_schedule(config, duration: float):
    switches = max(2, int(duration // SWITCH_EVERY))
    return testbed.PayloadSchedule.random(config.masses, switches, duration, np.random.default_rng([config.seed, 11]),
                                  min_dwell=MIN_DWELL, margin=3.0)


def switch_feedforward(name: str, per_mode, coefficients, pooled, rig):
    """A fresh feedforward (and its estimator, for switching) for one run."""
    if name in ("none", "analytic"):
        return make_feedforward_for(name, {}), None
    if name == "pooled":
        return make_feedforward_for("gp-sgn", {"gp-sgn": (pooled, None)}), None
    ffs = [make_feedforward_for("gp-sgn", {"gp-sgn": (gp, None)}) for gp in per_mode]
    if name == "oracle":
        return OracleFeedforward(ffs, rig.payloads), None
    if name == "oracle+tank":
        # the oracle's residual behind a tank that knows the mounted payload's values
        rack = rig.payloads
        return switch_tank(OracleFeedforward(ffs, rack), rig, lambda: (rack.inertia(rack.mode), rack.mgr(rack.mode))), None
    models = [controllers.RigidBodyModel(c) for c in coefficients]
    est = controllers.ModeEstimator(models, sigma=[ESTIMATOR_SIGMA] * len(models), sigma_floor=ESTIMATOR_SIGMA,
                                    dt=rig.dt)
    if name == "switching+tank":
        # switches at once: by the storage rule (module doc) a switch steps no storage, and a
        # switch put off renders the wrong payload's model until it is made
        ff = controllers.SwitchingFeedforward(est, ffs, name="switching")
        # the tank's load values follow the estimated payload: m g r the mode's gravity gain,
        # J the design inertia plus the payload's m r^2 at the mount radius (m = delta mgr / g r)
        gains = [c[1] for c in coefficients]
        values = [(DESIGN_INERTIA + (g - gains[0]) * MOUNT_RADIUS / 9.81, g) for g in gains]
        return switch_tank(ff, rig, lambda: values[est.mode]), est
    return controllers.SwitchingFeedforward(est, ffs, name="switching"), est


def switch_tank(ff, rig, plant):
    """The scenarios' energy tank around ``ff``, its load values (J, m g r) from ``plant``."""
    J, mgr = plant()
    return controllers.EnergyTank(ff, dt=rig.dt, load_inertia=J, mgr=mgr, capacity=TANK_CAPACITY,
                                  efficiency=TANK_EFFICIENCY, plant=plant, gain_error=TANK_SENSOR_BOUND[0],
                                  bias=TANK_SENSOR_BOUND[1])


def simulate_payload_switch(rig, ff, schedule, probe, seed: int, theta_init: float):
    """One zero-impedance run along ``probe`` with the payloads of ``schedule`` switched."""
    ctrl = impedance(rig, 0.0, 0.0, 0.0, ff)
    return testbed.run(rig, ctrl, len(probe.theta) * rig.dt, seed=seed, theta_init=theta_init, probe=probe, payloads=schedule)


def detection_metrics(history, schedule, traj) -> dict:
    """Latency (ms) from each true change to the estimator's first MAP update on the new
    mode, and false switches (MAP changes not within DETECTION_WINDOW s after a change
    or the start)."""
    t_h, mode_h = history.t, history.mode
    changes = list(zip(schedule.times, schedule.modes))
    latencies, visible = [], []
    for ts, k in changes:
        after = np.flatnonzero((t_h >= ts) & (mode_h == k))
        lat = float(t_h[after[0]] - ts) * 1e3 if len(after) else math.inf
        i = min(int(round(ts / traj.dt)), len(traj) - 1)
        latencies.append(lat)
        visible.append(abs(math.sin(float(traj.theta[i]))) > SIN_VISIBLE)
    switches = history.switch_times()
    # the start counts as a change to the initial mode: the estimator starts from a
    # uniform posterior and its first switch acquires the mode on, not a false one
    known = [(0.0, schedule.initial), *changes]
    false = [s for s in switches if not any(0 <= s - ts <= DETECTION_WINDOW for ts, _ in known)]
    first = np.flatnonzero(mode_h == schedule.initial)
    acquisition = float(t_h[first[0]]) * 1e3 if len(first) else math.inf
    minutes = float(traj.t[-1] + traj.dt) / 60.0
    lat_v = [v for v, ok in zip(latencies, visible) if ok]
    return dict(latency_ms=latencies, visible=visible,
                detection_latency_ms=dict(median=float(np.median(lat_v)) if lat_v else None,
                                          max=float(np.max(lat_v)) if lat_v else None,
                                          switches_counted=len(lat_v),
                                          rule=f"changes made where |sin theta| > {SIN_VISIBLE}"),
                detection_latency_all_ms=dict(median=float(np.median(latencies)), max=float(np.max(latencies))),
                false_switches=len(false), false_switches_per_minute=len(false) / minutes,
                initial_acquisition_ms=acquisition, false_switch_times_s=[float(x) for x in false],
                estimator_switches=len(switches), true_changes=len(changes))


def switch_passivity(traj, mode_in_use, potentials, rig, tank=None) -> dict:
    """Interval dissipation inequality over the whole run by the storage rule of the
    module doc: S = 1/2 J_k theta_dot^2 + m_k g r (1 - cos theta) + U_k(theta) (+ the
    tank's level T, J per step, for a guarded run), k the payload mounted: a payload's
    compensation potential travels with it.  A mount is a port of its own: the hand's
    work, the jump of S at the link's state when the payload is welded on (or taken
    off: negative), is booked as port input and reported (``mount_energy_J``).  A
    controller running another mode's model (detection latency, a deferred switch)
    applies p_in_use - p_k, which has no place in S: its work shows as injection.
    The intervals begin where the load is at rest (the probe's dwell at each turn), as
    in ``sea run passivity`` (``controllers.settled``: S does not book what the SEA holds
    at speed); ``worst_violation_any_start_J`` is the every-interval figure."""
    t, th, thd, K = traj.t, traj.theta, traj.theta_dot, len(potentials)
    Jk = np.array([rig.payloads.inertia(k) for k in range(K)])
    mgrk = np.array([rig.payloads.mgr(k) for k in range(K)])
    Uk = np.array([potentials[k](th) for k in range(K)])  # (K, n) J
    mode = traj.mode
    storage = 0.5 * Jk[mode] * thd ** 2 + mgrk[mode] * (1.0 - np.cos(th)) + Uk[mode, np.arange(len(t))]
    if tank is not None:  # J per control step, the level after the step's update
        storage = storage + tank[: len(t)]
    mounts = np.flatnonzero(np.diff(mode)) + 1
    new, old, x, v = mode[mounts], mode[mounts - 1], th[mounts], thd[mounts]
    # the payload and its compensation potential, at the mount state (same theta, theta_dot)
    mount = (0.5 * (Jk[new] - Jk[old]) * v ** 2 + (mgrk[new] - mgrk[old]) * (1.0 - np.cos(x))
             + Uk[new, mounts] - Uk[old, mounts])
    booked = np.zeros_like(t)
    booked[mounts] = mount
    port = controllers.step_energy(t, controllers.step_power(traj.tau_ext, thd)) + np.cumsum(booked)
    rest = controllers.settled(t, thd, speed=REST_SPEED, hold=REST_HOLD)
    verdict = controllers.interval_check(t, port, storage, TOL, start_ok=rest)
    wrong = mode_in_use[: len(t)] != mode
    return dict(passive=bool(verdict.passive), worst_violation_J=float(verdict.max_violation), tolerance_J=TOL,
                worst_violation_any_start_J=float(controllers.interval_check(t, port, storage, TOL).max_violation),
                worst_interval_s=[float(verdict.t1), float(verdict.t2)], mounts=int(len(mounts)),
                mount_energy_J=float(mount.sum()), mount_energies_J=[float(e) for e in mount],
                wrong_model_s=float(np.count_nonzero(wrong) * traj.dt), longest_wrong_model_s=longest_run(wrong) * traj.dt,
                rule="interval dissipation inequality (controllers.passivity.interval_check) over the whole run "
                     "from every rest, "
                     "storage with the mounted payload's values and model potential (it travels with the payload); "
                     "each mount is a port of its own (the jump of that storage at the mount, booked as input); "
                     "a wrong model in use (latency, deferral) is injection")


def longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True (steps)."""
    if not mask.any():
        return 0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return int(np.max(edges[1::2] - edges[::2]))
