"""``sea run identify``: the paper's identification run (Section VII, docs/design.md section 3).

High-gain PD position control sweeps the load quasi-statically over the range of
motion in both directions while a simulated hand pushes the contact site now and
then; the measured signals are filtered and downsampled to 20 Hz and labelled from
the force sensor.  Writes ``dataset.npz`` (the contract of docs/design.md section 5),
``summary.json``, ``identification.png`` and ``recording.rrd``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from controllers import PDPositionController
from learning import Dataset, save_dataset
from testbed import (ExplorationReference, HandPerturbation, LabelThresholds, Rig, downsample,
                     run)

from .cli import scenario_main
from .common import Progress, UsageError, prepare_out_dir, save_figure, versions, write_json
from .recording import Recording

NAME = "identify"
__all__ = ["NAME", "add_arguments", "identify", "execute", "main"]

#: The paper's length: about 330 samples at 20 Hz (docs/design.md section 3).
DEFAULT_DURATION = 16.5
QUICK_DURATION = 16.5  # the default already runs in seconds; --quick keeps the protocol
PD_KP, PD_KD = 20.0, 0.5  # N m/rad, N m s/rad: "high gain" against 0.8 N m pushes (0.04 rad)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--duration", type=float, default=None,
                   help=f"identification length in s (default {DEFAULT_DURATION}: about 330 samples at 20 Hz)")
    p.add_argument("--passes", type=int, default=2,
                   help="full sweeps of the range of motion (default 2: each region crossed twice each way)")
    p.add_argument("--amplitude", type=float, default=1.3, help="sweep amplitude in rad (default 1.3)")
    p.add_argument("--no-perturbation", action="store_true", help="no hand pushes (for a clean dataset)")


def identify(*, seed: int = 0, duration: float = DEFAULT_DURATION, passes: int = 2,
             amplitude: float = 1.3, perturb: bool = True, model: Path | None = None,
             progress=None):
    """Run the identification protocol; returns (rig, trajectory, samples, hand)."""
    if not (math.isfinite(duration) and duration > 0):
        raise UsageError(f"--duration must be a positive number of seconds, got {duration}")
    from learning import MIN_SAMPLES
    if duration < MIN_SAMPLES / 20.0:
        raise UsageError(f"--duration {duration} s gives fewer than {MIN_SAMPLES} samples at 20 Hz, "
                         f"the fewest the classifier accepts; use at least {MIN_SAMPLES / 20.0} s")
    if passes < 1:
        raise UsageError(f"--passes must be at least 1, got {passes}")
    if not 0 < amplitude <= 1.5:
        raise UsageError(f"--amplitude must be in (0, 1.5] rad (the range of motion), got {amplitude}")
    rig = Rig(model)
    ref = ExplorationReference(amplitude=amplitude, period=duration / passes)
    pd = PDPositionController(PD_KP, PD_KD, ref, ref.velocity, tau_max=rig.tau_max)
    rng = np.random.default_rng(seed)
    hand = HandPerturbation.random(duration, rng) if perturb else None
    traj = run(rig, pd, duration, seed=int(rng.integers(2**31)), hand=hand, progress=progress)
    samples = downsample(traj, thresholds=LabelThresholds())
    return rig, traj, samples, hand


def _figure(traj, samples):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    ax[0].plot(traj.t, traj.theta, lw=1, label="theta (true)")
    ax[0].plot(samples.t, samples.theta, ".", ms=3, label="theta, 20 Hz samples")
    ax[0].set_ylabel("theta [rad]")
    ax[1].plot(traj.t, traj.tau_meas, lw=0.5, alpha=0.5, label="spring torque sensor, 1 kHz")
    ax[1].plot(samples.t, samples.tau, ".", ms=3, label="tau, 20 Hz samples")
    ax[1].set_ylabel("tau [N m]")
    ax[2].plot(traj.t, traj.tau_ext, lw=1, color="k", label="tau_ext (force sensor)")
    colors = {0: "tab:green", 1: "tab:red", -1: "tab:orange"}
    names = {0: "unperturbed", 1: "perturbed", -1: "ambiguous"}
    for v in (0, 1, -1):
        m = samples.label == v
        ax[2].plot(samples.t[m], np.zeros(m.sum()) + (0.9 if v == 1 else -0.9 if v == 0 else 0.0),
                   "|", color=colors[v], label=f"{names[v]} ({m.sum()})")
    ax[2].set_ylabel("tau_ext [N m]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.legend(loc="upper right", fontsize=8)
        a.grid(alpha=0.3)
    fig.suptitle("Identification run: quasi-static PD sweeps with manual perturbation")
    return fig


def record(path: Path, traj, samples=None, *, app="sea-identify", extra=None) -> Path:
    """Write recording.rrd: /theta, /tau, /tau_ext time series and the /world view."""
    rec = Recording(app)
    rec.scalars("/theta", traj.t, traj.theta, name="theta")
    rec.scalars("/tau", traj.t, traj.tau_meas, name="spring torque (sensor)")
    rec.scalars("/tau_ext", traj.t, traj.tau_ext, name="tau_ext (force sensor)")
    if samples is not None:
        rec.scalars("/samples/tau", samples.t, samples.tau, name="tau, 20 Hz")
        rec.scalars("/samples/label", samples.t, samples.label, name="label")
    for p, (t, v, name) in (extra or {}).items():
        rec.scalars(p, t, v, name=name)
    probe_pos = None
    if np.any(np.isfinite(traj.probe_theta)):
        # the viewer's frame: axis along -y through the origin (scenarios.recording)
        r = traj.meta["contact_radius"]
        pt = traj.probe_theta
        probe_pos = np.stack([r * np.sin(pt), np.zeros_like(pt), -r * np.cos(pt)], axis=1)
    rec.actuator_world(traj.t, traj.theta, traj.theta_motor,
                       mallet_pos=traj.mallet_pos if np.any(np.isfinite(traj.mallet_pos)) else None,
                       probe_pos=probe_pos, contact_radius=traj.meta["contact_radius"])
    return rec.save(path)


def execute(args: argparse.Namespace, progress: Progress) -> dict:
    out = prepare_out_dir(args.out or Path("results") / NAME)
    duration = args.duration if args.duration is not None else (QUICK_DURATION if args.quick else DEFAULT_DURATION)
    rig, traj, samples, hand = identify(seed=args.seed, duration=duration, passes=args.passes,
                                        amplitude=args.amplitude, perturb=not args.no_perturbation,
                                        model=args.model, progress=progress.stage("identify: simulating"))
    labels = {name: int(np.sum(samples.label == v)) for name, v in
              (("unperturbed", 0), ("perturbed", 1), ("ambiguous", -1))}
    meta = dict(samples.meta, source="sea-testbed identify", seed=args.seed, duration_s=duration,
                passes=args.passes, amplitude_rad=args.amplitude,
                model=str(args.model) if args.model else "models/actuator.xml",
                plant=dict(mgr_Nm=rig.mgr, k_spring_Nm_per_rad=rig.k_spring,
                           load_inertia_kgm2=rig.load_inertia, contact_radius_m=rig.contact_radius))
    ds = Dataset(meta=meta, **samples.arrays())
    save_dataset(out / "dataset.npz", ds)
    save_figure(_figure(traj, samples), out / "identification.png")
    record(out / "recording.rrd", traj, samples)
    pd_cov = dict(theta_min=float(traj.theta.min()), theta_max=float(traj.theta.max()),
                  time_moving_positive=float(np.mean(traj.theta_dot > 0.05)),
                  time_moving_negative=float(np.mean(traj.theta_dot < -0.05)))
    summary = dict(
        scenario=NAME, seed=args.seed, samples=len(samples.t), rate_hz=samples.meta["rate_hz"],
        duration_s=duration, label_counts=labels,
        label_thresholds_Nm=samples.meta["label_thresholds_Nm"],
        perturbation=dict(episodes=len(hand.episodes) if hand else 0,
                          share_of_time=hand.share_of(duration) if hand else 0.0,
                          amplitude_range_Nm=[0.1, 0.8], duration_range_s=[0.3, 1.5]),
        coverage=pd_cov,
        parameters=dict(pd_kp=PD_KP, pd_kd=PD_KD, passes=args.passes, amplitude_rad=args.amplitude,
                        **meta["plant"], torque_loop=dict(kp=rig.config.torque_loop.kp, kd=rig.config.torque_loop.kd)),
        files=dict(dataset="dataset.npz", figure="identification.png", recording="recording.rrd"),
        versions=versions(),
    )
    write_json(out / "summary.json", summary)
    progress.note(f"identify: {len(samples.t)} samples ({labels}) -> {out}")
    return summary


main = scenario_main(__name__)


if __name__ == "__main__":
    sys.exit(main())
