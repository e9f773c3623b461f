"""The passivity experiment's runs, checks and verdict (docs/passivity.md): one impedance run
under strikes, a wall or from a displaced state (``simulate_passivity``), the wall's
schedule, the free ring-downs, the closed probe cycles, the decay after each wall release,
C7's wrong storage potentials, the verdict over every run and the metrics the summary
states.  ``scenarios.passivity`` runs them for each feedforward; the figures are
``scenarios.report.passivity``."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import controllers  # lazy packages: scipy and MuJoCo are imported when first used
import testbed

if TYPE_CHECKING:
    from controllers import PortEnergy, TankHistory
    from testbed import Rig, Trajectory, Wall

from .impedance import B_IMP, K_IMP, TANK_CAPACITY, TANK_EFFICIENCY, controller_potential, impedance, physical_energy
from .probe_cycles import PROBE_CYCLES, probe_schedule

__all__ = ["K_IMP", "B_IMP", "TOL", "STRICT_SHARE", "SATURATION_SETTLE", "RING_DOWN_STATES", "RING_DOWN_S", "RING_START",
           "RING_FLOOR", "RING_WINDOW", "REST_SPEED", "REST_HOLD", "WALL_DEPTH", "WALL_SPEED", "PassivityRun",
           "delivered", "simulate_passivity", "wall_schedule", "ring_down", "probe_runs", "release_decays", "c7_check",
           "verdict", "passivity_metrics", "delivered_summary"]

#: J. Absorbs the torque loop's lag behind tau_des during a strike (the controller's
#: potential assumes tau_des is applied exactly) and the integration error.
TOL = 0.01
#: The output-strict checks ask for this share of the damping the loop delivers,
#: B_imp - K_imp lag (``controllers.loop_damping``: the torque loop's lag makes the
#: virtual spring a negative damper), on the velocity as the loop delivers it (lagged)
#: and only where the command is not saturated (``controllers.lagged_damping_work``).
#: A tenth: any share > 0 fails a self-sustained oscillation (integral v theta_dot grows
#: without bound), and a tenth still passes viscous over-compensation 0.2 at B_imp 0.3,
#: K_imp 8.5, which physically decays (net damping 0.045; set on that grid cell,
#: docs/passivity.md, "The envelope").
STRICT_SHARE = 0.1
#: s: after a saturated step the torque loop needs about this long to track again.
SATURATION_SETTLE = 0.02
#: Free ring-downs: (theta_0 rad, theta_dot_0 rad/s), each RING_DOWN_S long; the
#: interval checks start RING_START s in (the rotor starts at the load's speed).
RING_DOWN_STATES = ((0.2, 0.0), (0.5, 0.0), (-0.3, 1.5), (0.0, -3.0), (0.0, 10.0), (0.6, -12.0), (-0.4, 15.0))
RING_DOWN_S, RING_START = 6.0, 0.05
#: A ring-down has decayed when the load's kinetic energy stays below RING_FLOOR J
#: over the last RING_WINDOW s (1e-5 J: 0.05 rad/s; a self-oscillation here carries
#: 1e-3 J or more).
RING_FLOOR, RING_WINDOW = 1e-5, 1.0
#: The interval checks begin only at rest: |theta_dot| < REST_SPEED rad/s for REST_HOLD s
#: (``controllers.settled``; longer than the torque loop's 7.7 ms lag, the velocity filter
#: and the 50 ms delay line of the grid's delayed field).
REST_SPEED, REST_HOLD = 0.05, 0.1
#: The wall: 200 N m/rad, 0.5 N m s/rad, pushing at 0.3 rad/s to +-1 rad.
WALL_DEPTH, WALL_SPEED = 1.0, 0.3


@dataclass(frozen=True)
class PassivityRun:
    """One run: trajectory, port energy with its verdicts, the guard's history (or
    None), the number of saturated steps and the longest saturated stretch (s); the
    output-strict damping (N m s/rad) and the damper work it multiplies (J s/rad / N m
    per sample, ``controllers.lagged_damping_work``); where the interval checks may
    begin (``controllers.settled``)."""

    traj: Trajectory
    energy: PortEnergy
    tank: TankHistory | None
    saturated: int
    longest_saturated_s: float = 0.0
    strict_damping: float = 0.0
    damping_work: np.ndarray | None = field(default=None, repr=False)
    start_ok: np.ndarray | None = field(default=None, repr=False)


def delivered(rig: Rig, K_imp: float, B_imp: float):
    """``controllers.loop_damping`` with the rig's torque loop, control period and velocity filter."""
    cfg = rig.config
    return controllers.loop_damping(K_imp, B_imp, Kp=cfg.torque_loop.Kp, Kd=cfg.torque_loop.Kd, dt=rig.dt,
                                    velocity_cutoff_hz=cfg.sensors.velocity_cutoff_hz)


def simulate_passivity(rig: Rig, ff, duration: float, *, strikes=(), wall: Wall | None = None, theta_init: float = 0.0,
                  theta_dot_init: float = 0.0, seed: int = 0, tol: float = TOL, K_imp: float = K_IMP,
                  B_imp: float = B_IMP, probe=None) -> PassivityRun:
    """One run under impedance control with ``ff`` and its passivity checks.

    The storage's controller potential is that of the saturated law
    (``ImpedanceController.saturation_correction``); the output-strict check asks for
    STRICT_SHARE of the delivered damping (:func:`delivered`) where not saturated; both
    interval checks begin only where the load is at rest (REST_SPEED, REST_HOLD).
    ``probe``: a ``testbed.ProbeDrive`` pinned to the contact site."""
    ctrl = impedance(rig, K_imp, B_imp, 0.0, ff)
    traj = testbed.run(rig, ctrl, duration, seed=seed, mallet=strikes, wall=wall, theta_init=theta_init, theta_dot_init=theta_dot_init,
                probe=probe)
    U, _ = controller_potential(ctrl, traj.theta)
    U = U + ctrl.saturation_correction(traj.theta)
    sat = controllers.saturation(traj.tau_des, traj.u, rig.tau_max, rig.dt)
    held = _held_energy(ff)
    loop = delivered(rig, K_imp, B_imp)
    # a field that books its delay line pays for it with a negative damper L delay, taken
    # from the delivered damping as the torque loop's lag is (controllers.DelayedField)
    damping = max(0.0, loop.damping - (getattr(ff, "negative_damping", 0.0) if held is not None else 0.0))
    work = controllers.lagged_damping_work(traj.t, traj.theta_dot, loop.velocity_lag, saturated=sat.mask,
                                           settle=SATURATION_SETTLE)
    rest = controllers.settled(traj.t, traj.theta_dot, speed=REST_SPEED, hold=REST_HOLD)
    history = ff.history() if hasattr(ff, "history") else None
    tank = None if history is None else history.tank
    # S >= min of the controller's potential over the joint range (the physical part is >= 0)
    lo, hi = rig.theta_limits
    U_range, _ = controller_potential(ctrl, grid := np.linspace(lo, hi, 2001))
    U_range = U_range + ctrl.saturation_correction(grid)
    bound = min(0.0, float(U_range.min()))  # the tank's part is >= 0 by design, which the verdict checks
    if tank is not None and tank.min() < bound - tol:
        bound = None  # an overdrawn tank: the textbook form falls back to the recorded minimum
    pe = controllers.port_energy_check(traj.t, traj.tau_ext, traj.theta_dot, physical_energy(rig, traj), U,
                                       traj.tau_spring, tol=tol, storage_lower_bound=bound,
                                       damping=STRICT_SHARE * damping,
                                       extra_storage=tank if held is None else (held if tank is None else tank + held),
                                       damping_work=work, start_ok=rest)
    return PassivityRun(traj, pe, history, sat.steps, sat.longest_s, STRICT_SHARE * damping, work, rest)


def _held_energy(ff):
    """J per control step that a feedforward's own state holds and books (a delay line:
    ``controllers.DelayedField(..., lipschitz=L)``), None when it books none."""
    # behind a guard the tank books the whole residual, the delay's share included
    if hasattr(ff, "history") or not getattr(ff, "books_storage", False):
        return None
    return ff.storage_history()


def wall_schedule(rig: Rig) -> Wall:
    """Push to +WALL_DEPTH, release, push to -WALL_DEPTH, release (16.7 s).  The second
    wall comes from beyond +WALL_DEPTH, so it meets the load wherever the first left it
    (with K_imp 0 the load need not be back at 0), and 3 s follow its release, so that
    the decay after it is checked too."""
    leg = dict(speed=WALL_SPEED, hold=0.3)
    return (testbed.Wall.push_and_release(rig.dt, side=-1.0, start=-0.1, depth=WALL_DEPTH, after=2.0, **leg)
            + testbed.Wall.push_and_release(rig.dt, side=1.0, start=WALL_DEPTH + 0.1, depth=-WALL_DEPTH, after=3.0, **leg))


def ring_down(rig: Rig, ff, theta_init: float, theta_dot_init: float, *, tol: float = TOL, K_imp: float = K_IMP,
              B_imp: float = B_IMP):
    """A free ring-down; returns (PassivityRun, RingDownVerdict)."""
    pr = simulate_passivity(rig, ff, RING_DOWN_S, theta_init=theta_init, theta_dot_init=theta_dot_init, tol=tol, K_imp=K_imp,
                       B_imp=B_imp)
    tr = pr.traj
    kinetic = 0.5 * rig.load_inertia * tr.theta_dot ** 2
    v = controllers.ring_down_check(tr.t, pr.energy.energy, pr.energy.storage, kinetic, tr.theta_dot,
                                    damping=pr.strict_damping, tol=tol, floor=RING_FLOOR, window=RING_WINDOW,
                                    damping_work=pr.damping_work, start=RING_START if theta_dot_init else 0.0,
                                    start_ok=pr.start_ok)
    return pr, v


def probe_runs(rig: Rig, ff_factory, *, tol: float = TOL, K_imp: float = K_IMP, B_imp: float = B_IMP) -> list:
    """:func:`simulate_passivity` on each closed probe cycle (``scenarios.protocols.probe_cycles``), a fresh feedforward each."""
    runs = []
    for A, speed in PROBE_CYCLES:
        probe = probe_schedule(rig, A, speed)
        runs.append(simulate_passivity(rig, ff_factory(), len(probe.theta) * rig.dt, probe=probe, tol=tol, K_imp=K_imp,
                                       B_imp=B_imp))
    return runs


def release_decays(rig: Rig, wall_run: PassivityRun) -> list:
    """``controllers.release_decay_check`` on the wall run: after each release the motion
    must decay before the wall comes back, when the loop delivers damping (> 0)."""
    damping = wall_run.strict_damping

    tr = wall_run.traj
    found = controllers.release_decay_check(tr.t, 0.5 * rig.load_inertia * tr.theta_dot ** 2, tr.tau_wall != 0.0,
                                            floor=RING_FLOOR, window=RING_WINDOW, storage=wall_run.energy.storage)
    return [dict(release_s=t, first_kinetic_J=k0, final_kinetic_J=k, decayed=bool(ok or damping == 0.0))
            for t, k0, k, ok in found]


def c7_check(ff, pr: PassivityRun, gp, tol: float) -> dict:
    """The wall run of the position-only ``ff`` (built from ``gp``) checked again with its
    storage potential swapped for the paper's printed formula, the sign-flipped erf
    potential, and none; the run's own storage is the correct case."""
    th = pr.traj.theta
    correct = ff.potential(th)
    rest = pr.energy.storage - correct  # load, virtual spring: the part that stays
    centers, weights, ls, _ = controllers.validate_expansion(gp.branch_average_expansion(ff.exact.branch_speed)
                                                             if ff.exact.branch_speed > 0 else gp.position_expansion())
    printed = controllers.paper_potential_as_printed(th, centers, weights, ls, float(gp.sigma_y_ * gp.y_scale_))
    variants = {"erf (correct)": correct, "paper as printed": printed, "sign-flipped": -correct,
                "none": np.zeros_like(th)}
    out = {}
    for name, U in variants.items():
        v = controllers.interval_check(pr.traj.t, pr.energy.energy, rest + U, tol)
        out[name] = dict(passive=v.passive, max_violation_J=v.max_violation, worst_interval_s=[v.t1, v.t2],
                         max_abs_potential_J=float(np.max(np.abs(U))))
    return out


def _tank_floor(strike_runs, wall_run, rings, probes=None) -> float | None:
    """The lowest tank level over every run (J; ring-downs after RING_START), None when unguarded."""
    tanks = [r.tank.tank for r in [*strike_runs, wall_run, *(probes or ())] if r.tank is not None]
    # a ring-down's first RING_START s are its initial condition's, as in its interval checks
    tanks += [pr.tank.tank[pr.traj.t >= RING_START] for pr, _ in rings if pr.tank is not None]
    return min(float(t.min()) for t in tanks) if tanks else None


def verdict(strike_runs, wall_run, rings, tol: float, releases=None, probes=None) -> dict:
    """passive, decided_by (the failed checks) and every check, over a feedforward's runs;
    ``releases``: :func:`release_decays` of the wall run, ``probes``: the closed probe
    cycles of :func:`probe_runs` (None: not checked)."""
    checks = {
        "strikes: dissipation from every rest": all(r.energy.interval.passive for r in strike_runs),
        "strikes: output-strict with a tenth of the delivered damping": all(r.energy.strict.passive for r in strike_runs),
        "wall: dissipation from every rest": wall_run.energy.interval.passive,
        "wall: output-strict with a tenth of the delivered damping": wall_run.energy.strict.passive,
        "ring-down: decays, no energy made": all(v.passive for _, v in rings),
    }
    if releases is not None:
        checks["wall: motion decays after each release"] = all(r["decayed"] for r in releases)
    if probes is not None:
        checks["probe cycles: dissipation from every rest"] = all(r.energy.interval.passive for r in probes)
        checks["probe cycles: output-strict from every rest"] = all(r.energy.strict.passive for r in probes)
    floor = _tank_floor(strike_runs, wall_run, rings, probes)
    if floor is not None:
        # S + T is a storage only while T >= 0: a guard that lets its tank run into debt
        # balances its books whatever it lets through
        checks["guard: tank never below -tol"] = floor >= -tol
    failed = [k for k, ok in checks.items() if not ok]
    return dict(passive=not failed, decided_by=failed or ["every check passed"], checks=checks)


def _saturation(runs) -> dict:
    return dict(saturated_steps=[r.saturated for r in runs],
                longest_saturated_s=max(r.longest_saturated_s for r in runs))


def passivity_metrics(strike_runs, wall_run, rings, tol: float, releases, probes) -> dict:
    verdicts = [r.energy.verdict for r in strike_runs]
    out = verdict(strike_runs, wall_run, rings, tol, releases, probes)
    out.update(
        max_interval_violation=max(r.energy.interval.max_violation for r in strike_runs),
        max_strict_violation=max(r.energy.strict.max_violation for r in strike_runs),
        min_energy=min(v.min_energy for v in verdicts),
        min_margin=min(v.min_margin for v in verdicts),
        t0_passive=all(v.passive for v in verdicts),
        textbook_passive=all(v.textbook_passive for v in verdicts),
        textbook_min_margin=min(v.textbook_min_margin for v in verdicts),
        storage_lower_bound=verdicts[0].storage_lower_bound,
        per_sequence=[dict(passive=r.energy.interval.passive and r.energy.strict.passive,
                           interval_violation=r.energy.interval.max_violation,
                           strict_violation=r.energy.strict.max_violation,
                           t0_min_margin=r.energy.verdict.min_margin,
                           worst_interval_s=[r.energy.strict.t1, r.energy.strict.t2]) for r in strike_runs],
        wall=dict(interval_violation=wall_run.energy.interval.max_violation,
                  strict_violation=wall_run.energy.strict.max_violation,
                  max_abs_theta=float(np.max(np.abs(wall_run.traj.theta))), releases=releases,
                  **_saturation([wall_run])),
        ring_down=[dict(theta_0=th0, theta_dot_0=thd0, passive=v.passive, decayed=v.decayed,
                        settle_time_s=v.settle_time, final_kinetic_J=v.final_kinetic,
                        strict_violation=v.dissipation.max_violation, saturated_steps=pr.saturated,
                        rms_theta_dot_last_s=float(np.sqrt(np.mean(pr.traj.theta_dot[pr.traj.t >= RING_DOWN_S - 1] ** 2))))
                   for (th0, thd0), (pr, v) in zip(RING_DOWN_STATES, rings)],
        probe_cycles=[dict(amplitude_rad=A, speed_rad_s=v, interval_violation=r.energy.interval.max_violation,
                           strict_violation=r.energy.strict.max_violation, saturated_steps=r.saturated)
                      for (A, v), r in zip(PROBE_CYCLES, probes)],
        **_saturation(strike_runs),
        max_abs_theta=max(float(np.max(np.abs(r.traj.theta))) for r in strike_runs),
        warnings=[r.traj.meta["warnings"] for r in strike_runs])
    tanks = [r.tank for r in strike_runs if r.tank is not None]
    if tanks:
        out["guard"] = dict(kind="tank", capacity_J=TANK_CAPACITY, efficiency=TANK_EFFICIENCY,
                            min_tank_J=_tank_floor(strike_runs, wall_run, rings, probes),
                            mean_scale_strikes=float(np.mean([h.scale.mean() for h in tanks])))
    return out


def delivered_summary(cfg) -> dict:
    """The damping the loop delivers at the config's gains, as the summary states it."""
    loop = delivered(testbed.Rig(cfg.model), cfg.K_imp, cfg.B_imp)
    return dict(damping=loop.damping, strict_damping=STRICT_SHARE * loop.damping, lag_s=loop.lag,
                velocity_lag_s=loop.velocity_lag, share=STRICT_SHARE, saturation_settle_s=SATURATION_SETTLE,
                ring_down_start_s=RING_START)
