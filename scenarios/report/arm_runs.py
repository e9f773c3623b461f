"""What ``sea run X --robot arm2`` shows (scenarios.arm_runs): summary.json and recording.rrd
(per-joint theta, theta_dot, tau and tau_ext of the run's main trajectory, the scenario's
own series, and the arm in 3D through ``Recording.chain_world``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..arm_runs import ArmRunResult
from ..cli.common import Progress, versions
from .arm import finish, passivity_summary
from .recording import Recording

__all__ = ["present", "record", "summary"]


def _identify(out) -> dict:
    s = out.samples
    return dict(samples=int(len(s.t)), perturbed=int((s.label == 1).sum()), duration_s=float(out.config.duration),
                tau_rms_Nm=np.sqrt(np.mean(s.tau ** 2, axis=0)).tolist(),
                theta_range_rad=[[float(s.theta[:, j].min()), float(s.theta[:, j].max())] for j in range(s.theta.shape[1])])


def _classify(out) -> dict:
    return {k: out[k] for k in ("sem", "oracle", "samples", "perturbed", "iterations")}


def _zero(out) -> dict:
    return dict(rms_force_N=out.rms_force, max_force_N=out.max_force, line_m=[list(p) for p in out.line],
                speed_m_s=out.config.speed)


def _stiffness(out) -> dict:
    return dict(K_commanded_N_m=out.K_commanded.tolist(), K_rendered_N_m=out.fit.K.tolist(),
                eigenvalues_rendered_N_m=list(out.fit.eigenvalues), eigenvalue_errors=out.eigenvalue_errors.tolist(),
                angle_rendered_deg=float(out.fit.angle), angle_error_deg=float(out.angle_error),
                x_0_m=out.x_0.tolist(), joint_stiffness_N_m_rad=out.joint_stiffness.tolist())


_PARTS = {"identify": _identify, "classify": _classify, "zero-impedance": _zero, "stiffness": _stiffness,
          "passivity": passivity_summary}


def summary(result: ArmRunResult) -> dict:
    """summary.json's content (units in the keys)."""
    c = result.config
    return dict(scenario=c.scenario, robot="arm2", seed=c.seed, quick=c.quick,
                identification_s=c.identification_s, result=_PARTS[c.scenario](result.out),
                files=dict(recording="recording.rrd"), versions=versions())


def record(path: Path, result: ArmRunResult) -> Path:
    """recording.rrd: per-joint series of the main run, the scenario's own, the arm in 3D."""
    traj, c = result.main, result.config
    rec = Recording(f"sea-{c.scenario}-arm2", key=f"seed={c.seed}")
    for j in range(traj.theta.shape[1]):
        for chan, unit in (("theta", "rad"), ("theta_dot", "rad/s"), ("tau_meas", "N m"), ("tau_ext", "N m")):
            rec.scalars(f"/joint_{j + 1}/{chan}", traj.t, getattr(traj, chan)[:, j], name=f"{chan}_{j + 1} [{unit}]")
    if c.scenario == "classify":
        rec.scalars("/separation/p_perturbed", result.out["t"], result.out["membership"], name="P(perturbed)")
        rec.scalars("/separation/truth", result.out["t"], result.out["label"], name="label (truth)")
    elif c.scenario == "passivity":
        for name, runs in result.out.runs.items():
            for r in runs:
                key = r.kind.replace(" ", "_")
                rec.scalars(f"/passivity/{name}/{key}/port_energy", r.traj.t, r.energy, name=f"E {name} {r.kind} [J]")
                rec.scalars(f"/passivity/{name}/{key}/storage", r.traj.t, r.storage - r.storage[0],
                            name=f"S - S0 {name} {r.kind} [J]")
    pts = np.array([result.chain.points(q) for q in traj.theta])  # (N, n + 1, 2): x, z in m
    rec.chain_world(traj.t, np.stack([pts[:, :, 0], np.zeros(pts.shape[:2]), pts[:, :, 1]], axis=2))
    return rec.save(path)


def present(result: ArmRunResult, out: Path, progress: Progress | None = None) -> dict:
    """Write recording.rrd and summary.json; returns the summary."""
    record(out / "recording.rrd", result)
    return finish(out, summary(result), progress, f"{result.config.scenario} --robot arm2")
