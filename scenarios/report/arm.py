"""What ``sea run arm`` shows (scenarios.arm): arm.png, recording.rrd (per-joint series,
P(perturbed), the tip forces and the arm in 3D) and summary.json."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from controllers import principal_axes

from ..arm import NAME, ArmResult
from ..cli.common import Progress, save_figure, versions, write_json
from ..cli.outdir import final_path
from .plotting import plt
from .recording import Recording

__all__ = ["present", "figure", "finish", "record", "summary", "passivity_summary"]


def _ellipse(K: np.ndarray, m: int = 120) -> np.ndarray:
    """(m, 2) N: the force K d over unit displacements d (m), the stiffness's ellipse."""
    a = np.linspace(0, 2 * np.pi, m)
    return (K @ np.vstack([np.cos(a), np.sin(a)])).T


def figure(result: ArmResult):
    """Separation (torques per joint, the true pushes and P(perturbed)), zero impedance's
    RMS tip force per feedforward, commanded against rendered stiffness ellipses."""
    s, z, k = result.identification.samples, result.zero, result.stiffness
    fig, ax = plt.subplots(1, 3, figsize=(17, 4.8), constrained_layout=True)
    for j in range(s.tau.shape[1]):
        ax[0].plot(s.t, s.tau[:, j], lw=0.8, label=f"tau joint {j + 1} [N m]")
    ax[0].fill_between(s.t, 0, 1, where=s.label == 1, color="tab:red", alpha=0.12, label="pushed (truth)",
                       transform=ax[0].get_xaxis_transform())
    ax[0].set_ylabel("tau [N m]")
    axp = ax[0].twinx()
    axp.plot(s.t, result.membership, color="k", lw=0.8, label="P(perturbed)")
    axp.set_ylim(-0.05, 1.05)
    axp.set_ylabel("P(perturbed)")
    axp.legend(loc="lower right", fontsize=7)
    sem = result.separation["sem"]
    ax[0].set_title(f"separation: kept {sem['kept']:.3f}, caught {sem['caught']:.3f}")
    ax[0].set_xlabel("time [s]")
    names = list(z.rms_force)
    ax[1].bar(range(len(names)), [z.rms_force[n] for n in names], color="tab:blue")
    ax[1].set_xticks(range(len(names)), names, rotation=20, fontsize=8)
    ax[1].set_ylabel("RMS force at the tip [N]")
    ax[1].set_title("zero impedance at the tip")
    for K, label, kw in ((k.K_commanded, "commanded", dict(color="k", ls="--")),
                         (k.fit.K, "rendered (learned)", dict(color="tab:green"))):
        e = _ellipse(K)
        ax[2].plot(e[:, 0], e[:, 1], label=label, **kw)
    ax[2].set_aspect("equal")
    ax[2].set_xlabel("force x [N] per m")
    ax[2].set_ylabel("force z [N] per m")
    soft, stiff = 100 * k.eigenvalue_errors
    ax[2].set_title(f"Cartesian stiffness: eigenvalues soft {soft:+.1f} %, stiff {stiff:+.1f} %, "
                    f"angle {k.angle_error:+.2f} deg", fontsize=9)
    for a in (ax[0], ax[2]):
        a.legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("The two-joint arm: separation, zero impedance and stiffness at the tip")
    return fig


def record(path: Path, result: ArmResult) -> Path:
    """recording.rrd: per-joint theta and tau of the pushed run, P(perturbed) and the truth,
    the tip force per feedforward of the zero-impedance runs, the arm in 3D."""
    traj, s = result.identification.traj, result.identification.samples
    rec = Recording("sea-arm", key=f"seed={result.config.seed}")
    n = np.atleast_2d(traj.theta.T).shape[0]
    for j in range(n):
        rec.scalars(f"/joint_{j + 1}/theta", traj.t, traj.theta[:, j], name=f"theta_{j + 1} [rad]")
        rec.scalars(f"/joint_{j + 1}/tau", traj.t, traj.tau_meas[:, j], name=f"tau_{j + 1} [N m]")
    rec.scalars("/separation/p_perturbed", s.t, result.membership, name="P(perturbed)")
    rec.scalars("/separation/truth", s.t, s.label, name="label (truth)")
    for name, (zt, _, f, _) in result.zero.runs.items():
        rec.scalars(f"/zero_impedance/{name}/tip_force", zt.t, np.hypot(f[:, 0], f[:, 1]), name=f"|f| {name} [N]")
    pts = np.array([result.chain.points(q) for q in traj.theta])  # (N, n + 1, 2): x, z in m
    rec.chain_world(traj.t, np.stack([pts[:, :, 0], np.zeros(pts.shape[:2]), pts[:, :, 1]], axis=2))
    return rec.save(path)


def passivity_summary(out) -> dict:
    """An ArmPassivityResult as summary.json states it: the verdict per feedforward, and per
    run its verdict, worst violation, port energies (J) and the torque loop's work."""
    runs = {name: {r.kind: dict(passive=r.verdict.passive, max_violation_J=r.verdict.max_violation,
                                port_energy_end_J=float(r.energy[-1]), tip_port_energy_end_J=float(r.energy_tip[-1]),
                                loop_work_worst_J=r.loop_work_worst) for r in rs}
            for name, rs in out.runs.items()}
    return dict(passive=out.passive, runs=runs)


def summary(result: ArmResult) -> dict:
    """summary.json's content (units in the keys)."""
    k, z = result.stiffness, result.zero
    w_cmd, angle_cmd = principal_axes(k.K_commanded)
    return dict(
        scenario=NAME, seed=result.config.seed, quick=result.config.quick,
        separation=dict(result.separation, sigma_d_Nm2=result.sigma_d.tolist()),
        zero_impedance=dict(rms_force_N=z.rms_force, max_force_N=z.max_force, line_m=[list(p) for p in z.line],
                            speed_m_s=z.config.speed),
        stiffness=dict(K_commanded_N_m=k.K_commanded.tolist(), K_rendered_N_m=k.fit.K.tolist(),
                       eigenvalues_commanded_N_m=list(w_cmd), eigenvalues_rendered_N_m=list(k.fit.eigenvalues),
                       eigenvalue_errors=k.eigenvalue_errors.tolist(), angle_commanded_deg=float(angle_cmd),
                       angle_rendered_deg=float(k.fit.angle), angle_error_deg=float(k.angle_error),
                       x_0_m=k.x_0.tolist(), joint_stiffness_N_m_rad=k.joint_stiffness.tolist()),
        passivity=passivity_summary(result.passivity),
        files=dict(figure="arm.png", recording="recording.rrd"), versions=versions())


def finish(out: Path, doc: dict, progress: Progress | None, label: str) -> dict:
    """Write ``doc`` as summary.json, say where the run went (``label``: -> OUT); returns ``doc``."""
    write_json(out / "summary.json", doc)
    if progress is not None:
        progress.note(f"{label}: -> {final_path(out)}")
    return doc


def present(result: ArmResult, out: Path, progress: Progress | None = None) -> dict:
    """Write arm.png, recording.rrd and summary.json; returns the summary."""
    save_figure(figure(result), out / "arm.png")
    record(out / "recording.rrd", result)
    return finish(out, summary(result), progress, "arm")
