"""``sea run stiffness``: render a pure stiffness K_imp = 3.5 N m/rad (paper Fig. 9).

The probe moves the load slowly to +-0.6 rad about theta_0 and back; the rendered
stiffness is the slope of interaction torque against angle, the loading and
unloading branches fitted apart and averaged (docs/design.md section 3), with its error
against 3.5 and the RMS distance from the ideal line, per feedforward.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from controllers import rendered_stiffness
from testbed import ProbeDrive, Rig, run

from .cli import scenario_main
from .common import Progress, UsageError, prepare_out_dir, save_figure, versions, write_json
from .experiments import (RENDER_FEEDFORWARDS, add_feedforward_arguments, add_guard_argument, check_guards,
                          configurations, feedforward_names, guard_names, impedance, learned_models,
                          make_feedforward_for, note_guard)
from .identify import record

NAME = "stiffness"
__all__ = ["NAME", "add_arguments", "execute", "main", "stiffness_run"]

K_IMP = 3.5  # N m/rad, the paper's Fig. 9
B_IMP = 0.1  # N m s/rad: K_imp = 3.5 with B_imp = 0 is linearly unstable (docs/design.md section 2)
AMPLITUDE = 0.6  # rad about theta_0
SPEED = 0.2  # rad/s: slow, so inertia and damping stay small against K (theta - theta_0)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_feedforward_arguments(p, RENDER_FEEDFORWARDS)
    add_guard_argument(p)
    p.add_argument("--k-imp", type=float, default=K_IMP, help=f"rendered stiffness in N m/rad (default {K_IMP})")
    p.add_argument("--b-imp", type=float, default=B_IMP, help=f"rendered damping in N m s/rad (default {B_IMP})")
    p.add_argument("--theta-0", type=float, default=0.0, help="rest angle in rad (default 0)")
    p.add_argument("--cycles", type=int, default=None, help="sweeps -0.6 -> +0.6 -> -0.6 (default 2, --quick 1)")


def stiffness_run(rig: Rig, ff, *, K_imp=K_IMP, B_imp=B_IMP, theta_0=0.0, cycles=2, seed=0):
    """One run; returns (trajectory, samples used for the fit, controller)."""
    lo, hi = theta_0 - AMPLITUDE, theta_0 + AMPLITUDE
    ctrl = impedance(rig, K_imp, B_imp, theta_0, ff)  # refuses K_imp >= k_s before anything runs
    probe = ProbeDrive.sweep((theta_0, hi) + (lo, hi) * cycles + (theta_0,), SPEED, rig.dt, ramp=0.3)
    traj = run(rig, ctrl, len(probe.theta) * rig.dt, seed=seed, theta0=theta_0, probe=probe)
    use = np.ones(len(traj), bool)
    use[: int(round(1.0 / rig.dt))] = False  # first second: the coupling settles
    return traj, use, ctrl


def _figure(results, K_imp, theta_0):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 6))
    x = np.linspace(theta_0 - AMPLITUDE, theta_0 + AMPLITUDE, 2)
    ax.plot(x, K_imp * (x - theta_0), "k--", lw=1.5, label=f"ideal K = {K_imp}")
    for name, (traj, use, fit) in results.items():
        ax.plot(traj.theta[use], traj.tau_ext[use], lw=0.8,
                label=f"{name}: slope {fit.slope:.2f}, RMS line error {fit.rms_line_error:.3f} N m")
    ax.set_xlabel("theta [rad]")
    ax.set_ylabel("interaction torque tau_ext [N m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Rendering a pure stiffness K_imp = {K_imp} N m/rad (paper Fig. 9)")
    return fig


def execute(args: argparse.Namespace, progress: Progress) -> dict:
    names = feedforward_names(args.feedforward, RENDER_FEEDFORWARDS)
    guards = guard_names(getattr(args, "guard", None))
    check_guards(names, getattr(args, "guard", None))
    cycles = args.cycles if args.cycles is not None else (1 if args.quick else 2)
    if cycles < 1:
        raise UsageError(f"--cycles must be at least 1, got {cycles}")
    if abs(args.theta_0) + AMPLITUDE > 1.5:
        raise UsageError(f"--theta-0 {args.theta_0} +- {AMPLITUDE} rad leaves the +-1.5 rad range of motion")
    rig = Rig(args.model)
    impedance(rig, args.k_imp, args.b_imp, args.theta_0, None)  # validate gains before any output
    out = prepare_out_dir(args.out or Path("results") / NAME)
    models = learned_models(args, out, names, progress)
    results, metrics, guard_logs = {}, {}, {}
    for name, make in configurations(names, guards, models, rig).items():
        ff = make()
        traj, use, _ = stiffness_run(rig, ff, K_imp=args.k_imp, B_imp=args.b_imp, theta_0=args.theta_0,
                                     cycles=cycles, seed=args.seed)
        fit = rendered_stiffness(traj.theta, traj.tau_ext, traj.theta_dot, K_ideal=args.k_imp,
                                 theta_0=args.theta_0, use=use)
        results[name] = (traj, use, fit)
        metrics[name] = dict(stiffness_slope=fit.slope, stiffness_error=fit.error,
                             stiffness_relative_error=fit.error / args.k_imp, rms_line_error=fit.rms_line_error,
                             slope_loading_up=fit.slope_up, slope_moving_down=fit.slope_down,
                             friction_band=0.5 * (fit.offset_up - fit.offset_down), warnings=traj.meta["warnings"])
        note_guard(name, ff, traj.t, metrics, guard_logs)
        progress.note(f"stiffness {name:>10}: slope {fit.slope:.3f} N m/rad, RMS line error {fit.rms_line_error:.4f} N m")
    variants = {}
    if "gp" in names:  # the paper's literal evaluation at theta_dot = 0, for comparison
        traj, use, _ = stiffness_run(rig, make_feedforward_for("gp", models, branch_evaluation=False),
                                     K_imp=args.k_imp, B_imp=args.b_imp, theta_0=args.theta_0, cycles=cycles,
                                     seed=args.seed)
        fit = rendered_stiffness(traj.theta, traj.tau_ext, traj.theta_dot, K_ideal=args.k_imp,
                                 theta_0=args.theta_0, use=use)
        variants["gp-zero-velocity"] = dict(stiffness_slope=fit.slope, rms_line_error=fit.rms_line_error)
    save_figure(_figure(results, args.k_imp, args.theta_0), out / "stiffness.png")
    main_name = "gp" if "gp" in results else names[0]
    extra = {f"/feedforward/{n}/tau_ext": (r[0].t, r[0].tau_ext, f"tau_ext ({n})") for n, r in results.items()}
    for n, (t, h) in list(guard_logs.items())[:1]:
        extra["/guard/tank"] = (t, h.tank, f"tank level ({n}), J")
        extra["/guard/scale"] = (t, h.scale, f"residual scale ({n})")
    record(out / "recording.rrd", results[main_name][0], app="sea-stiffness", extra=extra)
    summary = dict(scenario=NAME, seed=args.seed, feedforward=metrics, variants=variants, recorded_run=main_name,
                   protocol=dict(K_imp=args.k_imp, B_imp=args.b_imp, theta_0=args.theta_0, amplitude_rad=AMPLITUDE,
                                 probe_speed_rad_s=SPEED, cycles=cycles,
                                 metric="slope of tau_ext vs theta, branches by direction of motion fitted apart "
                                        "and averaged; RMS of tau_ext - K (theta - theta_0)"),
                   models={n: str(p) for n, (_, p) in models.items()},
                   units=dict(stiffness="N m/rad", torque="N m", angle="rad"),
                   files=dict(figure="stiffness.png", recording="recording.rrd"), versions=versions())
    write_json(out / "summary.json", summary)
    return summary


main = scenario_main(__name__)


if __name__ == "__main__":
    sys.exit(main())
