"""What ``sea run modes`` shows (scenarios.modes): one model file per mode, modes.json,
labels.npz, Fig. 5 with the mode labels, recording.rrd and summary.json ``modes``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from learning import save_mode_index, save_model
from learning.dataset import atomic_savez

from ..cli.common import Progress, prepare_out_dir, save_figure, versions, write_json
from ..modes import NAME, ModesResult
from . import identify as identify_report
from .plotting import plt
from .recording import Recording

__all__ = ["present", "write_labels", "mode_summary", "figure", "record"]


def write_labels(path: Path, perturbed, p_perturbed, mode=None, p_mode=None) -> None:
    """labels.npz, for other tools (allow_pickle=False): per sample ``perturbed`` (0/1),
    ``p_perturbed`` (posterior marginal from the chains), and with modes ``mode`` (int)
    and ``p_mode`` (n, K); missing ones are left out."""
    arrays = {}
    if perturbed is not None:
        arrays.update(perturbed=np.asarray(perturbed, dtype=np.int8), p_perturbed=np.asarray(p_perturbed, float))
    if mode is not None:
        arrays.update(mode=np.asarray(mode, dtype=np.int64), p_mode=np.asarray(p_mode, float))
    atomic_savez(str(path), arrays)


def mode_summary(ds, m) -> dict:
    """summary.json ``modes``: K, how it was chosen, per-mode hyperparameters with
    units, accuracy after the best permutation and the confusion."""
    per_mode = []
    for k, gp in enumerate(m.gps):
        hp = gp.hyperparameters()
        per_mode.append(dict(mode=k, samples=int(np.sum(m.labels == k)), gravity_gain_Nm=m.gravity_gains[k]
                             if m.gravity_gains else None,
                             lengthscale=[l_["physical"] for l_ in hp["lengthscale"]],
                             sigma_y_Nm=hp["sigma_y"]["physical"], sigma_n_Nm=hp["sigma_n"]["physical"]))
    choices = m.choices or {}
    out = dict(n_modes=m.n_modes, chosen_by=f"--modes auto: {choices['n_modes']['rule']}"
               if m.selection is not None else "given (--modes K)",
               selection=m.selection, choices=choices, feature_set=m.feature_set, per_mode=per_mode,
               units="lengthscale in each feature's unit (rad, rad/s, rad/s^2, -); sigma_y, sigma_n and the "
                     "gravity gain (m g r) in N m",
               accuracy=m.accuracy, permutation=None if m.permutation is None else list(m.permutation),
               confusion=None if m.confusion is None else m.confusion.tolist(),
               confusion_rows="true mode (dataset 'mode', -1 samples left out); columns: found mode after "
                              "the permutation",
               samples_left_out=None if ds.mode is None else int(np.sum(ds.mode < 0)))
    if m.perturbed is not None and ds.label is not None:
        lab = ds.label
        out["perturbed"] = dict(caught_rate=float(np.mean(m.perturbed[lab == 1] == 1)) if np.any(lab == 1) else None,
                                kept_rate=float(np.mean(m.perturbed[lab == 0] == 0)) if np.any(lab == 0) else None)
    return out


def figure(ds, m, path: Path) -> None:
    """Fig. 5 with modes: tau coloured by the found mode, the true mode, P(mode)."""
    fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    colors = plt.get_cmap("tab10")
    for k in range(m.n_modes):
        sel = m.labels == k
        ax[0].plot(ds.t[sel], ds.tau[sel], "o", ms=3, color=colors(k), label=f"found mode {k} ({sel.sum()})")
    if m.perturbed is not None:
        sel = m.perturbed == 1
        ax[0].plot(ds.t[sel], ds.tau[sel], "kx", ms=4, label=f"found perturbed ({sel.sum()})")
    ax[0].set_ylabel("tau [N m]")
    ax[0].set_title("Payload modes found without labels (paper Fig. 5, K modes)")
    if ds.mode is not None:
        ax[1].step(ds.t, ds.mode, where="mid", color="k", lw=1.5, label="true mode (-1: changing)")
        shown = np.array(m.permutation)[m.labels] if m.permutation is not None else m.labels
        ax[1].step(ds.t, shown, where="mid", color="tab:red", lw=1, alpha=0.8, label="found mode (permuted)")
    else:
        ax[1].step(ds.t, m.labels, where="mid", color="tab:red", lw=1, label="found mode")
    ax[1].set_ylabel("mode")
    for k in range(m.n_modes):
        ax[2].plot(ds.t, m.membership[:, k], lw=1, color=colors(k), label=f"P(mode {k})")
    if m.p_perturbed is not None:
        ax[2].plot(ds.t, m.p_perturbed, lw=1, color="k", ls="--", label="P(perturbed)")
    ax[2].set_ylabel("posterior")
    ax[2].set_ylim(-0.05, 1.05)
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    save_figure(fig, path)


def record(path: Path, ds, m, seed: int) -> None:
    """recording.rrd: theta, tau, the found (and true) mode and the posteriors."""
    rec = Recording("sea-classify", key=f"modes:seed={seed}:{ds.meta.get('seed')}")
    rec.scalars("/theta", ds.t, ds.theta, name="theta")
    rec.scalars("/tau", ds.t, ds.tau, name="tau (spring torque)")
    rec.scalars("/mode/found", ds.t, m.labels.astype(float), name="found mode")
    if ds.mode is not None:
        rec.scalars("/mode/true", ds.t, ds.mode.astype(float), name="true mode")
    for k in range(m.n_modes):
        rec.scalars(f"/mode/posterior/{k}", ds.t, m.membership[:, k], name=f"P(mode {k})")
    if m.p_perturbed is not None:
        rec.scalars("/membership", ds.t, m.p_perturbed, name="P(perturbed)")
    rec.save(path)


def present(result: ModesResult, out: Path, progress: Progress | None = None) -> dict:
    """Write the per-mode models, modes.json, labels.npz, the figure, the recording and
    summary.json; returns the summary."""
    cfg, ds, m = result.config, result.dataset, result.modes
    source = result.source
    if result.identify is not None:
        identify_report.present(result.identify, prepare_out_dir(out / "identify"), progress)
        source = str(out / "identify" / "dataset.npz")
    names = [f"model_mode{k}.npz" for k in range(m.n_modes)]
    for k, (name, gp) in enumerate(zip(names, m.gps)):
        save_model(out / name, gp, extra=dict(feature_set=m.feature_set, dataset=source, mode=k))
    masses = ds.meta.get("payload_masses_kg")
    save_mode_index(out / "modes.json", names, feature_set=m.feature_set, gravity_gains=m.gravity_gains,
                    payload_masses=[masses[p] for p in m.permutation]
                    if masses is not None and m.permutation is not None and len(masses) >= m.n_modes else None,
                    coefficients=m.coefficients or None)
    write_labels(out / "labels.npz", m.perturbed, m.p_perturbed, m.labels, m.membership)
    figure(ds, m, out / "fig5_modes.png")
    record(out / "recording.rrd", ds, m, cfg.seed)
    summary = dict(scenario=NAME, seed=cfg.seed, dataset=source, samples=len(ds.t), features=cfg.features,
                   sampling=result.rate, modes=mode_summary(ds, m), fit_time_s=result.timing,
                   files=dict(models=names, index="modes.json", labels="labels.npz", figures=["fig5_modes.png"],
                              recording="recording.rrd"),
                   versions=versions())
    write_json(out / "summary.json", summary)
    return summary
