"""``sea run passivity``: impulse passivity under mallet strikes (paper Fig. 10).

Impedance control (K_imp = 3.5, B_imp = 0.1 N m s/rad) with each feedforward while a
rubber mallet strikes the contact site many times at random instants, sides and
speeds (1-3 m/s).  Port power P = tau_ext theta_dot and energy E(t) = integral of P;
the verdict is the storage form E(t) >= S(t) - S(0) - tol (DESIGN.md section 3), S
the load's energy behind an ideal torque source (kinetic + gravity: the SEA's rotor
and spring are inside the source, see ``testbed.Rig.storage_energy``) plus the
controller's potential (virtual spring and, for ``gp``, the erf potential of the
position-only feedforward, paper Section V with DESIGN.md section 4's correction).
The textbook form E(t) >= -(S(0) - min S) is reported too, with min S bounded over
the whole joint range, not the run.  ``viscous-overcomp`` (tau_ff = 0.4 theta_dot,
far above the true 0.01) must come out active; ``gp`` passive on every sequence.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from controllers import port_energy_check
from testbed import Rig, random_strikes, run

from .cli import scenario_main
from .common import Progress, UsageError, prepare_out_dir, save_figure, versions, write_json
from .experiments import (PASSIVITY_FEEDFORWARDS, VISCOUS_BETA_HAT, add_feedforward_arguments,
                          controller_potential, feedforward_names, impedance, learned_models,
                          make_feedforward_for, physical_energy)
from .recording import Recording

NAME = "passivity"
__all__ = ["NAME", "add_arguments", "execute", "main", "passivity_run", "TOL"]

K_IMP, B_IMP = 3.5, 0.1
#: J. Absorbs the torque loop's lag behind tau_des during a strike (the controller's
#: potential assumes tau_des is applied exactly) and trapezoid integration error.
TOL = 0.01


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_feedforward_arguments(p, PASSIVITY_FEEDFORWARDS)
    p.add_argument("--strikes", type=int, default=None, help="strikes per sequence (default 24, --quick 8)")
    p.add_argument("--sequences", type=int, default=None,
                   help="independent random strike sequences per feedforward (default 3, --quick 2)")
    p.add_argument("--tol", type=float, default=TOL, help=f"passivity tolerance in J (default {TOL})")


def passivity_run(rig: Rig, ff, strikes, duration: float, *, seed: int = 0, tol: float = TOL,
                  K_imp: float = K_IMP, B_imp: float = B_IMP):
    """One strike sequence; returns (trajectory, PortEnergy, potential_includes_feedforward, n_saturated)."""
    ctrl = impedance(rig, K_imp, B_imp, 0.0, ff)
    traj = run(rig, ctrl, duration, seed=seed, mallet=strikes)
    U, with_ff = controller_potential(ctrl, traj.theta)
    # S >= min of the controller potential over the joint range (the physical part is >= 0)
    lo, hi = rig.theta_limits
    U_range, _ = controller_potential(ctrl, np.linspace(lo, hi, 2001))
    pe = port_energy_check(traj.t, traj.tau_ext, traj.theta_dot, physical_energy(rig, traj), U,
                           traj.tau_spring, tol=tol, storage_lower_bound=min(0.0, float(U_range.min())))
    saturated = int(np.count_nonzero(np.abs(traj.u) >= rig.tau_max)) + ctrl.n_saturated
    return traj, pe, with_ff, saturated


def _figures(runs, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = "gp" if "gp" in runs else next(iter(runs))
    traj, pe, _, _ = runs[name][0]
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    ax[0].plot(traj.t, traj.tau_ext, lw=0.8, color="k")
    ax[0].set_ylabel("tau_ext [N m]")
    ax[0].set_title(f"Mallet strikes with the '{name}' feedforward (paper Fig. 10)")
    ax[1].plot(traj.t, pe.power, lw=0.8, label="port power tau_ext theta_dot")
    ax[1].plot(traj.t, pe.actuator_power, lw=0.8, alpha=0.7, label="power from actuator tau theta_dot")
    ax[1].set_ylabel("power [W]")
    ax[2].plot(traj.t, pe.energy, label="port energy E(t)")
    ax[2].plot(traj.t, pe.storage - pe.storage[0], label="stored S(t) - S(0)")
    ax[2].plot(traj.t, pe.margin, label="dissipated E - (S - S(0))")
    ax[2].set_ylabel("energy [J]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper left") if a is not ax[0] else None
    save_figure(fig, out / "passivity.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    for n, seqs in runs.items():
        for k, (tr, p, _, _) in enumerate(seqs):
            ax.plot(tr.t, p.margin, lw=1, color=f"C{list(runs).index(n)}", label=n if k == 0 else None)
    ax.axhline(-runs[name][0][1].verdict.tol, color="r", ls="--", lw=1, label="-tol")
    ax.set_yscale("symlog", linthresh=0.05)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("E(t) - (S(t) - S(0)) [J]")
    ax.set_title("Passivity margin per feedforward, every strike sequence (negative = active)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, out / "passivity_margins.png")


def _record(path, runs):
    rec = Recording("sea-passivity")
    name = "gp" if "gp" in runs else next(iter(runs))
    traj, pe, _, _ = runs[name][0]
    rec.scalars("/power", traj.t, pe.power, name=f"port power ({name})")
    rec.scalars("/energy", traj.t, pe.energy, name=f"port energy ({name})")
    rec.scalars("/storage", traj.t, pe.storage - pe.storage[0], name="S(t) - S(0)")
    rec.scalars("/actuator_power", traj.t, pe.actuator_power, name="tau theta_dot")
    rec.scalars("/theta", traj.t, traj.theta, name="theta")
    rec.scalars("/tau", traj.t, traj.tau_meas, name="spring torque (sensor)")
    rec.scalars("/tau_ext", traj.t, traj.tau_ext, name="tau_ext (force sensor)")
    for n, seqs in runs.items():
        tr, p, _, _ = seqs[0]
        rec.scalars(f"/feedforward/{n}/power", tr.t, p.power, name=f"power ({n})")
        rec.scalars(f"/feedforward/{n}/energy", tr.t, p.energy, name=f"energy ({n})")
        rec.scalars(f"/feedforward/{n}/margin", tr.t, p.margin, name=f"margin ({n})")
    rec.actuator_world(traj.t, traj.theta, traj.theta_motor, mallet_pos=traj.mallet_pos,
                       contact_radius=traj.meta["contact_radius"])
    return rec.save(path)


def execute(args: argparse.Namespace, progress: Progress) -> dict:
    names = feedforward_names(args.feedforward, PASSIVITY_FEEDFORWARDS)
    n_strikes = args.strikes if args.strikes is not None else (8 if args.quick else 24)
    n_seq = args.sequences if args.sequences is not None else (2 if args.quick else 3)
    if n_strikes < 1 or n_seq < 1:
        raise UsageError("--strikes and --sequences must be at least 1")
    if not args.tol >= 0:
        raise UsageError(f"--tol must be >= 0 J, got {args.tol}")
    duration = 1.0 + 1.2 * n_strikes  # s: about one strike every 1.2 s
    rig = Rig(args.model)
    out = prepare_out_dir(args.out or Path("results") / NAME)
    models = learned_models(args, out, names, progress)
    rng = np.random.default_rng(args.seed)
    sequences = [random_strikes(duration, np.random.default_rng(rng.integers(2**31)), n=n_strikes)
                 for _ in range(n_seq)]
    runs, metrics = {}, {}
    for name in names:
        runs[name] = []
        for k, strikes in enumerate(sequences):
            ff = make_feedforward_for(name, models)
            runs[name].append(passivity_run(rig, ff, strikes, duration, seed=args.seed + k, tol=args.tol))
        verdicts = [pe.verdict for _, pe, _, _ in runs[name]]
        metrics[name] = dict(
            passive=all(v.passive for v in verdicts),
            min_energy=min(v.min_energy for v in verdicts),
            min_margin=min(v.min_margin for v in verdicts),
            textbook_passive=all(v.textbook_passive for v in verdicts),
            per_sequence=[dict(passive=v.passive, min_energy=v.min_energy, min_margin=v.min_margin,
                               worst_time=v.worst_time) for v in verdicts],
            storage_includes_feedforward_potential=runs[name][0][2],
            textbook_min_margin=min(v.textbook_min_margin for v in verdicts),
            storage_lower_bound=verdicts[0].storage_lower_bound,
            saturated_steps=[sat for _, _, _, sat in runs[name]],
            max_abs_theta=max(float(np.max(np.abs(tr.theta))) for tr, _, _, _ in runs[name]),
            warnings=[tr.meta["warnings"] for tr, _, _, _ in runs[name]])
        progress.note(f"passivity {name:>16}: passive={metrics[name]['passive']} "
                      f"min margin {metrics[name]['min_margin']:.4f} J")
    _figures(runs, out)
    _record(out / "recording.rrd", runs)
    summary = dict(scenario=NAME, seed=args.seed, feedforward=metrics, tol_J=args.tol,
                   protocol=dict(K_imp=K_IMP, B_imp=B_IMP, theta_0=0.0, strikes_per_sequence=n_strikes,
                                 sequences=n_seq, duration_s=duration, mallet_speed_m_s=[1.0, 3.0],
                                 viscous_beta_hat=VISCOUS_BETA_HAT,
                                 verdict="passive iff E(t) >= S(t) - S(0) - tol for all t on every sequence",
                                 storage="load kinetic + gravity + virtual spring + feedforward potential "
                                         "(erf form for gp; none for gp-sgn and viscous-overcomp, whose "
                                         "verdict is then a conservative heuristic)",
                                 strikes=[[dict(t=s.t, speed=s.speed, side=s.side) for s in seq] for seq in sequences]),
                   models={n: str(p) for n, (_, p) in models.items()},
                   units=dict(energy="J", power="W", torque="N m"),
                   files=dict(figures=["passivity.png", "passivity_margins.png"], recording="recording.rrd"),
                   versions=versions())
    write_json(out / "summary.json", summary)
    return summary


main = scenario_main(__name__)


if __name__ == "__main__":
    sys.exit(main())
