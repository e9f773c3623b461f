"""What ``sea run payload-switch`` shows (scenarios.payload_switch): payload_switch.png,
recording.rrd and summary.json."""
from __future__ import annotations

from pathlib import Path

from ..cli.common import Progress, save_figure, versions, write_json
from ..payload_switch import NAME, RANGE, SPEED, PayloadSwitchResult
from .plotting import plt
from .recording import Recording

__all__ = ["present", "figure", "record"]


def figure(result: PayloadSwitchResult):
    """Interaction torque per feedforward, the mode posterior, the true and estimated mode."""
    fig, ax = plt.subplots(3, 1, figsize=(12, 8.5), sharex=True)
    for name in result.runs:
        traj, _ = result.runs[name]
        ax[0].plot(traj.t, traj.tau_ext, lw=0.7, label=f"{name}: RMS {result.rms[name]:.3f} N m")
    ax[0].set_ylabel("interaction torque [N m]")
    ax[0].set_title("Zero impedance while the payload changes")
    h = result.history
    for k in range(h.posterior.shape[1]):
        ax[1].plot(h.t, h.posterior[:, k], lw=1, label=f"P(mode {k} = {result.config.masses[k]:g} kg)")
    ax[1].set_ylabel("mode posterior")
    traj = result.runs["switching"][0]
    ax[2].step(traj.t, traj.mode, where="post", color="k", lw=1.5, label="true mode")
    ax[2].step(h.t, h.mode, where="post", color="tab:red", lw=1, label="estimated mode (MAP)")
    ax[2].set_ylabel("mode")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    return fig


def record(path: Path, result: PayloadSwitchResult, seed: int) -> None:
    """recording.rrd: theta, every run's tau_ext, the true and estimated mode, the posterior."""
    rec = Recording("sea-payload-switch", key=f"seed={seed}")
    traj = result.runs["switching"][0]
    rec.scalars("/theta", traj.t, traj.theta, name="theta")
    for name in result.runs:
        t, _ = result.runs[name]
        rec.scalars(f"/interaction/{name}", t.t, t.tau_ext, name=f"tau_ext, {name}")
    rec.scalars("/mode/true", traj.t, traj.mode.astype(float), name="true mode")
    h = result.history
    for k in range(h.posterior.shape[1]):
        rec.scalars(f"/mode/posterior/{k}", h.t, h.posterior[:, k], name=f"P(mode {k})")
    rec.scalars("/mode/estimated", h.t, h.mode.astype(float), name="estimated mode")
    rec.save(path)


def present(result: PayloadSwitchResult, out: Path, progress: Progress | None = None) -> dict:
    """Write payload_switch.png, recording.rrd and summary.json; returns the summary."""
    cfg, det = result.config, result.detection
    save_figure(figure(result), out / "payload_switch.png")
    record(out / "recording.rrd", result, cfg.seed)
    r = result.rms
    summary = dict(
        scenario=NAME, seed=cfg.seed, quick=cfg.quick,
        feedforward={n: dict(rms_interaction_torque=r[n]) for n in r},
        ratios=dict(switching_over_oracle=r["switching"] / r["oracle"],
                    switching_over_pooled=r["switching"] / r["pooled"] if "pooled" in r else None),
        detection_latency_ms=det["detection_latency_ms"], detection_latency_all_ms=det["detection_latency_all_ms"],
        false_switches_per_minute=det["false_switches_per_minute"], detection=det,
        passive=result.passivity["switching"]["passive"], passivity=result.passivity,
        schedule=dict(masses_kg=list(cfg.masses), switch_times_s=list(result.schedule.times),
                      modes=[result.schedule.initial, *result.schedule.modes]),
        learning=result.learning,
        protocol=dict(K_imp=0.0, B_imp=0.0, probe_speed_rad_s=SPEED, range_rad=[-RANGE, RANGE], cycles=cfg.cycles,
                      metric="RMS of tau_ext over the constant-velocity stretches (N m)"),
        units=dict(torque="N m", latency="ms", energy="J"),
        files=dict(figure="payload_switch.png", recording="recording.rrd"), versions=versions())
    write_json(out / "summary.json", summary)
    if progress is not None:
        progress.note(f"payload-switch: switching/oracle {summary['ratios']['switching_over_oracle']:.2f}, "
                      f"switching/pooled {summary['ratios']['switching_over_pooled']:.2f} -> {out}")
    return summary
