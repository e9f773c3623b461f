"""What ``sea run identify`` shows (scenarios.identify): dataset.npz, identification.png,
recording.rrd (the time series and the /world view, also the rendering experiments')
and summary.json."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from learning import save_dataset

from ..cli.common import Progress, save_figure, versions, write_json
from ..cli.outdir import final_path
from ..identify import NAME, PD_KD, PD_KP, IdentifyResult
from .plotting import plt
from .recording import Recording

__all__ = ["present", "record", "figure", "payload_summary"]


def figure(traj, samples):
    """The run at 1 kHz and its 20 Hz samples: theta, the spring torque (and the payload
    mode), tau_ext with the labels."""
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
    if samples.mode is not None:  # payload mode on a second axis of the torque panel
        axm = ax[1].twinx()
        axm.step(traj.t, traj.mode, where="post", color="tab:purple", lw=1.2, label="payload mode (true)")
        axm.set_ylabel("payload mode")
        axm.set_yticks(sorted(set(traj.mode.tolist())))
        axm.legend(loc="lower right", fontsize=8)
    for a in ax:
        a.legend(loc="upper right", fontsize=8)
        a.grid(alpha=0.3)
    fig.suptitle("Identification run: quasi-static PD sweeps with manual perturbation")
    return fig


def record(path: Path, traj, samples=None, *, app="sea-identify", extra=None) -> Path:
    """Write recording.rrd: /theta, /tau, /tau_ext time series and the /world view."""
    rec = Recording(app, key=f"seed={getattr(traj, 'meta', {}).get('seed')}")
    rec.scalars("/theta", traj.t, traj.theta, name="theta")
    rec.scalars("/tau", traj.t, traj.tau_meas, name="spring torque (sensor)")
    rec.scalars("/tau_ext", traj.t, traj.tau_ext, name="tau_ext (force sensor)")
    if samples is not None:
        rec.scalars("/samples/tau", samples.t, samples.tau, name="tau, 20 Hz")
        rec.scalars("/samples/label", samples.t, samples.label, name="label")
    for p, (t, v, name) in (extra or {}).items():
        rec.scalars(p, t, v, name=name)
    if not hasattr(traj, "probe_theta"):  # the ODE plant: no bench, no 3D view
        return rec.save(path)
    probe_pos = None
    if np.any(np.isfinite(traj.probe_theta)):
        # the viewer's frame: axis along -y through the origin (scenarios.report.recording)
        r = traj.meta["contact_radius"]
        pt = traj.probe_theta
        probe_pos = np.stack([r * np.sin(pt), np.zeros_like(pt), -r * np.cos(pt)], axis=1)
    rec.actuator_world(traj.t, traj.theta, traj.theta_motor,
                       mallet_pos=traj.mallet_pos if np.any(np.isfinite(traj.mallet_pos)) else None,
                       probe_pos=probe_pos, contact_radius=traj.meta["contact_radius"])
    return rec.save(path)


def payload_summary(result: IdentifyResult) -> dict | None:
    """Masses, changes and samples per mode (summary.json ``payloads``), None without."""
    sched, mode = result.payloads, result.samples.mode
    if sched is None:
        return None
    return dict(masses_kg=list(sched.masses), switch_times_s=list(sched.times),
                modes=[sched.initial, *sched.modes], mgr_Nm=result.dataset.meta["payload_mgr_Nm"],
                samples_per_mode={str(k): int(np.sum(mode == k)) for k in range(len(sched.masses))},
                samples_during_change=int(np.sum(mode == -1)))


def present(result: IdentifyResult, out: Path, progress: Progress | None = None) -> dict:
    """Write dataset.npz, identification.png, recording.rrd and summary.json; returns the summary."""
    cfg, traj, samples, hand = result.config, result.traj, result.samples, result.hand
    labels = {name: int(np.sum(samples.label == v)) for name, v in
              (("unperturbed", 0), ("perturbed", 1), ("ambiguous", -1))}
    save_dataset(out / "dataset.npz", result.dataset)
    save_figure(figure(traj, samples), out / "identification.png")
    record(out / "recording.rrd", traj, samples)
    _ode = result.dataset.meta.get("ode_identification", {})  # the ODE plant's own protocol, if it ran
    coverage = dict(theta_min=float(traj.theta.min()), theta_max=float(traj.theta.max()),
                    time_moving_positive=float(np.mean(traj.theta_dot > 0.05)),
                    time_moving_negative=float(np.mean(traj.theta_dot < -0.05)))
    summary = dict(
        scenario=NAME, seed=cfg.seed, samples=len(samples.t), rate_hz=samples.meta["rate_hz"],
        duration_s=cfg.duration, label_counts=labels, label_thresholds_Nm=samples.meta["label_thresholds_Nm"],
        perturbation=dict(episodes=len(hand.episodes) if hand else 0,
                          share_of_time=hand.share_of(cfg.duration) if hand else 0.0,
                          amplitude_range_Nm=list(cfg.push_amplitude), duration_range_s=[0.3, 1.5]),
        coverage=coverage,
        payloads=payload_summary(result),
        parameters=dict(pd_kp=_ode.get("pd_kp", PD_KP), pd_kd=_ode.get("pd_kd", PD_KD), passes=cfg.passes,
                        amplitude_rad=_ode.get("amplitude", cfg.amplitude), plant=cfg.plant,
                        **result.plant, torque_loop=result.torque_loop),
        files=dict(dataset="dataset.npz", figure="identification.png", recording="recording.rrd"),
        versions=versions())
    write_json(out / "summary.json", summary)
    if progress is not None:
        progress.note(f"identify: {len(samples.t)} samples ({labels}) -> {final_path(out)}")
    return summary
