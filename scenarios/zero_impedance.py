"""``sea run zero-impedance``: render zero impedance (paper Fig. 8, docs/design.md section 3).

K_imp = 0: a probe pinned to the contact site drives the load back and forth at a
constant angular velocity over the range of motion; the interaction torque it feels
is what the feedforward failed to compensate (gravity, friction).  The metric is the
RMS interaction torque over the constant-velocity stretches, per feedforward.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from controllers import rms_over
from testbed import ProbeDrive, Rig, run

from .cli import scenario_main
from .common import Progress, UsageError, prepare_out_dir, save_figure, versions, write_json
from .experiments import (RENDER_FEEDFORWARDS, add_feedforward_arguments, add_guard_argument, check_guards,
                          configurations, feedforward_names, guard_names, impedance, learned_models,
                          make_feedforward_for, note_guard)
from .identify import record

NAME = "zero-impedance"
__all__ = ["NAME", "add_arguments", "execute", "main", "zero_impedance_run"]

SPEED = 0.5  # rad/s, docs/design.md section 3 (+-0.5 rad/s)
RANGE = 1.2  # rad: sweeps over +-1.2, inside the +-1.5 range of motion
SETTLE = 0.3  # s after reaching cruise left out of the metric (the probe coupling's transient)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_feedforward_arguments(p, RENDER_FEEDFORWARDS)
    add_guard_argument(p)
    p.add_argument("--speed", type=float, default=SPEED, help=f"probe speed in rad/s (default {SPEED})")
    p.add_argument("--cycles", type=int, default=None, help="back-and-forth sweeps (default 2, --quick 1)")


def zero_impedance_run(rig: Rig, ff, *, speed: float = SPEED, cycles: int = 2, seed: int = 0):
    """One run; returns (trajectory, metric mask, controller)."""
    waypoints = (-RANGE,) + (RANGE, -RANGE) * cycles
    probe = ProbeDrive.sweep(waypoints, speed, rig.dt)
    ctrl = impedance(rig, 0.0, 0.0, 0.0, ff)
    traj = run(rig, ctrl, len(probe.theta) * rig.dt, seed=seed, theta0=-RANGE, probe=probe)
    # constant-velocity stretches, less a settling time after each reaches cruise
    cruise = probe.cruise[: len(traj)]
    start = np.flatnonzero(np.diff(cruise.astype(int)) == 1) + 1
    mask = cruise.copy()
    for s in start:
        mask[s: s + int(round(SETTLE / rig.dt))] = False
    return traj, mask, ctrl


def _figure(results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for name, (traj, mask, rms) in results.items():
        ax[0].plot(traj.theta[mask], traj.tau_ext[mask], ".", ms=1, label=f"{name}: RMS {rms:.3f} N m")
        ax[1].plot(traj.t, traj.tau_ext, lw=0.8, label=name)
    ax[0].axhline(0, color="k", lw=0.8)
    ax[0].set_xlabel("theta [rad]")
    ax[0].set_ylabel("interaction torque tau_ext [N m]")
    ax[0].set_title("constant-velocity stretches")
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("tau_ext [N m]")
    ax[1].set_title("whole run")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(f"Rendering zero impedance (paper Fig. 8): probe at +-{SPEED} rad/s")
    return fig


def execute(args: argparse.Namespace, progress: Progress) -> dict:
    names = feedforward_names(args.feedforward, RENDER_FEEDFORWARDS)
    guards = guard_names(getattr(args, "guard", None))
    check_guards(names, getattr(args, "guard", None))
    if not 0 < args.speed <= 2.0:
        raise UsageError(f"--speed must be in (0, 2] rad/s (faster leaves no constant-velocity stretch "
                         f"over the range), got {args.speed}")
    cycles = args.cycles if args.cycles is not None else (1 if args.quick else 2)
    if cycles < 1:
        raise UsageError(f"--cycles must be at least 1, got {cycles}")
    out = prepare_out_dir(args.out or Path("results") / NAME)
    rig = Rig(args.model)
    models = learned_models(args, out, names, progress)
    results, metrics, guard_logs = {}, {}, {}
    for name, make in configurations(names, guards, models, rig).items():
        ff = make()
        traj, mask, _ = zero_impedance_run(rig, ff, speed=args.speed, cycles=cycles, seed=args.seed)
        rms = rms_over(traj.tau_ext, mask)
        results[name] = (traj, mask, rms)
        up, down = mask & (traj.theta_dot > 0), mask & (traj.theta_dot < 0)
        metrics[name] = dict(rms_interaction_torque=rms,
                             rms_moving_up=rms_over(traj.tau_ext, up), rms_moving_down=rms_over(traj.tau_ext, down),
                             max_abs_interaction_torque=float(np.max(np.abs(traj.tau_ext[mask]))),
                             warnings=traj.meta["warnings"])
        note_guard(name, ff, traj.t, metrics, guard_logs)
        progress.note(f"zero-impedance {name:>10}: RMS interaction torque {rms:.4f} N m")
    variants = {}
    if "gp" in names:  # the paper's literal evaluation at theta_dot = 0, for comparison
        traj, mask, _ = zero_impedance_run(rig, make_feedforward_for("gp", models, branch_evaluation=False),
                                           speed=args.speed, cycles=cycles, seed=args.seed)
        variants["gp-zero-velocity"] = dict(rms_interaction_torque=rms_over(traj.tau_ext, mask))
    save_figure(_figure(results), out / "zero_impedance.png")
    main_name = "gp" if "gp" in results else names[0]
    traj = results[main_name][0]
    extra = {f"/feedforward/{n}/tau_ext": (r[0].t, r[0].tau_ext, f"tau_ext ({n})") for n, r in results.items()}
    for n, (t, h) in list(guard_logs.items())[:1]:
        extra["/guard/tank"] = (t, h.tank, f"tank level ({n}), J")
        extra["/guard/scale"] = (t, h.scale, f"residual scale ({n})")
    record(out / "recording.rrd", traj, app="sea-zero-impedance", extra=extra)
    summary = dict(scenario=NAME, seed=args.seed, feedforward=metrics, variants=variants, recorded_run=main_name,
                   protocol=dict(K_imp=0.0, B_imp=0.0, probe_speed_rad_s=args.speed, range_rad=[-RANGE, RANGE],
                                 cycles=cycles, settle_s=SETTLE,
                                 metric="RMS of tau_ext over constant-velocity stretches (N m)"),
                   models={n: str(p) for n, (_, p) in models.items()}, units=dict(torque="N m", angle="rad"),
                   files=dict(figure="zero_impedance.png", recording="recording.rrd"), versions=versions())
    write_json(out / "summary.json", summary)
    return summary


main = scenario_main(__name__)


if __name__ == "__main__":
    sys.exit(main())
