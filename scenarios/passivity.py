"""``sea run passivity``: is each impedance controller passive? (paper Fig. 10, Sec. VI)

Impedance control (default K_imp = 3.5, B_imp = 0.1 N m s/rad; ``--k-imp``, ``--b-imp``) with each feedforward, each
feedforward with a residual also behind the energy-tank guard (``NAME+tank``), in
three kinds of run (docs/passivity.md):

* mallet strikes: many random strike sequences (speeds 1-3 m/s);
* a wall: a stiff one-sided spring-damper pushes the load slowly to +1 rad, lets go,
  then to -1 rad, lets go; the port energy is measured at the contact;
* free ring-downs from displaced states and speeds, nothing touching the load;
* closed probe cycles: a probe pinned to the contact site drives the load around
  +A -> -A -> +A from rest, three times, at three amplitudes and speeds.

On each run, with E(t) the port energy (tau_ext theta_dot integrated) and S(t) the
storage (the load's kinetic and gravity energy behind an ideal torque source, the
virtual spring, the potential of the feedforward's position part, and a guard's
tank), two interval checks (``controllers.interval_check``): the dissipation
inequality S(t2) - S(t1) <= E(t2) - E(t1) + tol over every interval that begins with
the load at rest (S does not book what the SEA holds at speed), and its
output-strict form with STRICT_SHARE of the damping the loop delivers through its
torque loop (B_imp - K_imp lag), acting on the lagged velocity and off where the
command saturates.  The storage uses the clipped law's potential.  A ring-down, and the
motion after each wall release, must also decay.  The verdict is passive only when every check
on every run passes, and the summary says which failed.  The t = 0 form and the
textbook bound of the earlier verdict are kept in the summary for comparison.

C7: on the wall run the position-only ``gp`` is checked again with wrong storage
potentials (the paper's printed formula, the sign-flipped erf potential, none):
the correct erf potential must pass and each wrong one fail.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import controllers  # lazy packages: scipy and MuJoCo are imported when first used
import testbed

if TYPE_CHECKING:
    from controllers import PortEnergy, TankHistory
    from testbed import Rig, Trajectory, Wall

from .cli.common import Progress, UsageError
from .cli.registry import scenario_main
from .experiments import (PASSIVITY_FEEDFORWARDS, TANK_CAPACITY, TANK_EFFICIENCY, ExperimentConfig, configurations, controller_potential,
                          impedance, learned_models, overcomp_value, physical_energy)
from .passivity_probes import PROBE_CYCLES, probe_schedule

NAME = "passivity"
__all__ = ["NAME", "PassivityConfig", "PassivityResult", "run_passivity", "delivered_summary", "main",
           "simulate_passivity", "K_IMP", "B_IMP", "wall_schedule", "ring_down",
           "c7_check", "verdict", "PassivityRun", "TOL", "RING_DOWN_STATES", "STRICT_SHARE", "delivered", "probe_runs",
           "REST_SPEED", "REST_HOLD"]

K_IMP, B_IMP = 3.5, 0.1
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
    """:func:`simulate_passivity` on each closed probe cycle (``scenarios.passivity_probes``), a fresh feedforward each."""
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


def _metrics(strike_runs, wall_run, rings, tol: float, releases, probes) -> dict:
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


@dataclass(frozen=True)
class PassivityConfig(ExperimentConfig):
    """Impedance K_imp, B_imp (default K_IMP, B_IMP) with each feedforward (and guard) under ``sequences``
    random strike sequences of ``strikes`` strikes (None: 10 x 24, --quick 3 x 8), the
    wall run and the free ring-downs; ``overcomp`` is c (N m) of coulomb-overcomp and
    beta_hat (N m s/rad) of viscous-overcomp; ``tol`` J."""

    ALLOWED = PASSIVITY_FEEDFORWARDS
    overcomp: float | None = None
    strikes: int | None = None
    sequences: int | None = None
    tol: float = TOL
    K_imp: float = K_IMP
    B_imp: float = B_IMP

    def __post_init__(self):
        super().__post_init__()
        overcomp_value(self.overcomp)
        if self.n_strikes < 1 or self.n_sequences < 1:
            raise UsageError("--strikes and --sequences must be at least 1")
        if not self.tol >= 0:
            raise UsageError(f"--tol must be >= 0 J, got {self.tol}")
        self.check_size()
        if (self.K_imp, self.B_imp) != (K_IMP, B_IMP):
            # the spring stiffness is the model's: this check loads it
            impedance(testbed.Rig(self.model), self.K_imp, self.B_imp, 0.0, None)  # refuses K_imp >= k_s, negative gains

    def simulated_seconds(self) -> float:
        """Per run: the strike sequences, the wall (its schedule's 16.7 s), the ring-downs, the probe cycles (11.6 s)."""
        wall_s, probes_s = 16.7, 11.6
        return self.n_runs * (self.n_sequences * self.duration + wall_s + len(RING_DOWN_STATES) * RING_DOWN_S + probes_s)

    @property
    def n_strikes(self) -> int:
        return self.strikes if self.strikes is not None else (8 if self.quick else 24)

    @property
    def n_sequences(self) -> int:
        return self.sequences if self.sequences is not None else (3 if self.quick else 10)

    @property
    def duration(self) -> float:
        return 1.0 + 1.2 * self.n_strikes  # s: about one strike every 1.2 s


@dataclass(frozen=True)
class PassivityResult:
    """Per feedforward label: the strike runs, the wall run, the ring-downs and the
    metrics with the verdict; the strike sequences; C7 on the wall run of ``gp``; the probe cycles."""

    config: PassivityConfig
    runs: dict = field(repr=False)
    walls: dict = field(repr=False)
    rings: dict = field(repr=False)
    metrics: dict
    sequences: list = field(repr=False)
    wall: Wall = field(repr=False)
    c7: dict | None
    models: dict = field(repr=False)
    classify: object = field(repr=False)
    probes: dict = field(default_factory=dict, repr=False)


def run_passivity(config: PassivityConfig, progress: Progress | None = None) -> PassivityResult:
    """Every feedforward (and guard) through strikes, the wall and ring-downs; no files."""
    overcomp = config.overcomp
    rig = testbed.Rig(config.model)
    models, made = learned_models(config, progress)
    configs = configurations(config.names, config.guards, models, rig, overcomp)
    rng = np.random.default_rng(config.seed)
    sequences = [testbed.random_strikes(config.duration, np.random.default_rng(rng.integers(2**31)), n=config.n_strikes)
                 for _ in range(config.n_sequences)]
    wall, tol = wall_schedule(rig), config.tol
    gains = dict(tol=tol, K_imp=config.K_imp, B_imp=config.B_imp)
    runs, walls, rings, probes, metrics = {}, {}, {}, {}, {}
    for label, make in configs.items():
        runs[label] = [simulate_passivity(rig, make(), config.duration, strikes=strikes, seed=config.seed + k, **gains)
                       for k, strikes in enumerate(sequences)]
        walls[label] = simulate_passivity(rig, make(), len(wall.theta) * rig.dt, wall=wall, seed=config.seed, **gains)
        rings[label] = [ring_down(rig, make(), th0, thd0, **gains) for th0, thd0 in RING_DOWN_STATES]
        probes[label] = probe_runs(rig, make, **gains)
        metrics[label] = m = _metrics(runs[label], walls[label], rings[label], tol, release_decays(rig, walls[label]),
                                      probes[label])
        if progress is not None:
            progress.note(f"passivity {label:>22}: {'passive' if m['passive'] else 'ACTIVE'} "
                          f"({'; '.join(m['decided_by'])})")
    c7 = c7_check(configs["gp"](), walls["gp"], models["gp"][0], tol) if "gp" in walls else None
    return PassivityResult(config, runs, walls, rings, metrics, sequences, wall, c7, models, made, probes)


def delivered_summary(cfg: PassivityConfig) -> dict:
    """The damping the loop delivers at the config's gains, as the summary states it."""
    loop = delivered(testbed.Rig(cfg.model), cfg.K_imp, cfg.B_imp)
    return dict(damping=loop.damping, strict_damping=STRICT_SHARE * loop.damping, lag_s=loop.lag,
                velocity_lag_s=loop.velocity_lag, share=STRICT_SHARE, saturation_settle_s=SATURATION_SETTLE,
                ring_down_start_s=RING_START)


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
