"""What ``sea run classify`` shows (scenarios.classify): the model files, Figs. 5-7,
labels.npz, recording.rrd and summary.json (``--modes`` is the modes experiment: scenarios.report.modes)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from learning import FEATURE_SETS, Dataset, confusion, make_features, save_model

from ..classify import FEATURES, NAME, ClassifyResult
from ..protocols.classify import PAPER
from ..cli.common import Progress, prepare_out_dir, save_figure, versions, write_json
from ..cli.outdir import final_path
from . import identify as identify_report
from . import modes as modes_report
from .plotting import plt
from .recording import Recording

if TYPE_CHECKING:
    from learning import ClassificationResult

__all__ = ["present", "fig5", "fig_model", "record", "hyperparameter_summary"]


def present(result: ClassifyResult, out: Path, progress: Progress | None = None) -> dict:
    """Write the model files, Figs. 5-7, recording.rrd and summary.json (and, when
    identify ran first, its files under ``out/identify``); returns the summary."""
    cfg, ds, head = result.config, result.dataset, result.head
    source = result.source
    if result.identify is not None:
        identify_report.present(result.identify, prepare_out_dir(out / "identify"), progress)
        source = final_path(out / "identify" / "dataset.npz")
    for fs, r in result.fits.items():
        save_model(out / FEATURES[fs], r.gp, extra=dict(feature_set=fs, dataset=source))
    fig5(ds, head, out / "fig5_classification.png")
    fig_model(ds, result.fits["nominal"],
               "Regressed model, nominal state x = [theta, theta_dot, theta_ddot] (paper Fig. 6)",
               out / "fig6_model_nominal.png")
    fig_model(ds, result.fits["augmented"],
               "Regressed model, augmented state x = [theta, theta_dot, theta_ddot, sgn(theta_dot)] (paper Fig. 7)",
               out / "fig7_model_augmented.png")
    record(out / "recording.rrd", ds, head, cfg.seed)
    modes_report.write_labels(out / "labels.npz", head.labels, head.membership)

    def conf_dict(labels):
        return None if ds.label is None else confusion(labels, ds.label).as_dict()

    summary = dict(
        scenario=NAME, seed=cfg.seed, dataset=source, samples=len(ds.t), features=cfg.features,
        sampling=result.rate, confusion=conf_dict(head.labels),
        label_thresholds_Nm=ds.meta.get("label_thresholds_Nm", "not stated by the dataset"),
        ambiguous_samples_left_out=None if ds.label is None else int(np.sum(ds.label == -1)),
        confusion_by_features={fs: conf_dict(r.labels) for fs, r in result.fits.items()},
        hyperparameters=hyperparameter_summary(head, cfg.features),
        selection=head.selection.as_json() if head.selection is not None else dict(
            chosen=dict(mean=head.sem.mean, standstill_speed=head.sem.standstill_speed,
                        label_threshold=_label_threshold(head.sem)), criterion="none: the defaults (no --select)"),
        hyperparameters_by_features={fs: r.hyperparameters for fs, r in result.fits.items()},
        baselines={n: dict(confusion=conf_dict(b.labels_)) for n, b in result.baselines.items()},
        heldout_torque_rmse_Nm=result.heldout,
        sampler=dict(chains=[vars(c) if hasattr(c, "__dict__") else c for c in head.sem.chains_],
                     iterations=len(head.trace), chain_choice=_chain_choice(head.sem),
                     threshold_choice=_threshold_choice(head.sem)),
        fit_time_s=result.timing, paper=PAPER,
        files=dict(models=FEATURES, figures=["fig5_classification.png", "fig6_model_nominal.png",
                                             "fig7_model_augmented.png"], recording="recording.rrd",
                   labels="labels.npz"),
        versions=versions())
    write_json(out / "summary.json", summary)
    return summary


def _label_threshold(sem) -> float:
    """The threshold on P(perturbed) the labels were drawn at (given, or chosen: learning/sem/threshold.py)."""
    c = getattr(sem, "threshold_choice_", None)
    return float(sem.label_threshold if c is None else c.chosen)


def _threshold_choice(sem) -> dict:
    """How the label threshold was chosen (learning/sem/threshold.py), JSON-ready."""
    c = getattr(sem, "threshold_choice_", None)
    if c is None:
        return dict(chosen=float(sem.label_threshold), criterion="given (label_threshold)")
    return c.as_json()


def _chain_choice(sem) -> dict:
    """How the kept chain was chosen (learning/sem/chain_choice.py), JSON-ready."""
    c = getattr(sem, "chain_choice_", None)
    if c is None:
        return dict(chosen=int(sem.best_chain_), criterion="the highest mean complete-data objective")
    return dict(chosen=c.chosen, criterion=c.criterion, scores_nats=[float(v) for v in c.scores],
                common_samples=c.common_samples)


def fig5(ds: Dataset, res, path: Path):
    fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    lab = res.labels
    for v, c, n in ((0, "tab:green", "nominal"), (1, "tab:red", "perturbed")):
        m = lab == v
        ax[0].plot(ds.t[m], ds.tau[m], "o", ms=3, color=c, label=f"classified {n} ({m.sum()})")
    ax[0].set_ylabel("tau [N m]")
    ax[0].set_title("Classification of the identification samples (paper Fig. 5)")
    if ds.label is not None:
        for v, c, n in ((0, "tab:green", "unperturbed"), (1, "tab:red", "perturbed"), (-1, "tab:orange", "ambiguous")):
            m = ds.label == v
            ax[1].plot(ds.t[m], ds.tau[m], "o", ms=3, color=c, label=f"ground truth {n} ({m.sum()})")
        wrong = ((ds.label == 0) & (lab == 1)) | ((ds.label == 1) & (lab == 0))
        ax[1].plot(ds.t[wrong], ds.tau[wrong], "kx", ms=6, label=f"misclassified ({wrong.sum()})")
    else:
        ax[1].plot(ds.t, ds.tau, "o", ms=3, color="0.6", label="no ground truth in this dataset")
    ax[1].set_ylabel("tau [N m]")
    ax[2].plot(ds.t, res.membership, lw=1, label="P(perturbed)")
    ax[2].set_ylabel("P(perturbed)")
    ax[2].set_ylim(-0.05, 1.05)
    if ds.tau_ext is not None:  # its own axis: a probability and a torque do not share a scale
        right = ax[2].twinx()
        right.plot(ds.t, np.abs(ds.tau_ext), lw=1, color="k", alpha=0.5, label="|tau_ext| (force sensor)")
        right.set_ylabel("|tau_ext| [N m]")
        right.legend(fontsize=8, loc="upper left")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    save_figure(fig, path)


def fig_model(ds: Dataset, res, title: str, path: Path):
    """The regressed model over theta at constant velocities (paper Figs. 6 and 7)."""
    gp, fs = res.gp, res.feature_set
    nominal = res.labels == 0
    fig, ax = plt.subplots(figsize=(9, 5.5))
    up, down = nominal & (ds.theta_dot > 0), nominal & (ds.theta_dot < 0)
    ax.plot(ds.theta[up], ds.tau[up], "^", ms=3, color="tab:blue", alpha=0.6, label="nominal samples, theta_dot > 0")
    ax.plot(ds.theta[down], ds.tau[down], "v", ms=3, color="tab:orange", alpha=0.6, label="nominal samples, theta_dot < 0")
    th = np.linspace(ds.theta.min(), ds.theta.max(), 200)
    v = gp.branch_speed()
    branches = []
    for vel, c in ((v, "tab:blue"), (-v, "tab:orange"), (0.0, "k")):
        cols = [th, np.full_like(th, vel), np.zeros_like(th)]
        if fs == "augmented":
            cols.append(np.full_like(th, np.sign(vel)))
        mu, var = gp.predict(np.column_stack(cols), return_var=True)
        sd = np.sqrt(var)
        branches.append(mu)
        ax.plot(th, mu, color=c, lw=2, label=f"GP mean, theta_dot = {vel:+.2f} rad/s, theta_ddot = 0")
        ax.fill_between(th, mu - 2 * sd, mu + 2 * sd, color=c, alpha=0.15,
                        label=f"+-2 sd of the mean, theta_dot = {vel:+.2f} rad/s")
    ax.plot(th, 0.5 * (branches[0] + branches[1]), "k--", lw=1.5,
            label="branch average: the position-only feedforward 'gp'" if fs == "nominal"
            else "branch average (position only); 'gp-sgn' follows each branch")
    ax.set_xlabel("theta [rad]")
    ax.set_ylabel("tau [N m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path)


def record(path: Path, ds: Dataset, res, seed: int):
    rec = Recording("sea-classify", key=f"seed={seed}:{ds.meta.get('seed')}")
    rec.scalars("/theta", ds.t, ds.theta, name="theta")
    rec.scalars("/tau", ds.t, ds.tau, name="tau (spring torque)")
    if ds.tau_ext is not None:
        rec.scalars("/tau_ext", ds.t, ds.tau_ext, name="tau_ext (window mean)")
    rec.scalars("/membership", ds.t, res.membership, name="P(perturbed)")
    rec.scalars("/labels/classified", ds.t, res.labels.astype(float), name="classified (1 = perturbed)")
    if ds.label is not None:
        rec.scalars("/labels/ground_truth", ds.t, ds.label, name="ground truth (-1 ambiguous)")
    mu = res.gp.predict(make_features(ds, res.feature_set))
    rec.scalars("/tau_model", ds.t, mu, name="GP mean")
    rec.actuator_world(ds.t, ds.theta, ds.theta, max_rate_hz=20.0)
    return rec.save(path)


def hyperparameter_summary(head: ClassificationResult, features: str) -> dict:
    hp = head.hyperparameters
    return dict(
        lengthscale=[l_["physical"] for l_ in hp["lengthscale"]],
        sigma_y=hp["sigma_y"]["physical"], sigma_n=hp["sigma_n"]["physical"], sigma_d=hp["sigma_d"]["physical"],
        feature_names=list(FEATURE_SETS[features]), detail=hp,
        units="lengthscale in each feature's unit (rad, rad/s, rad/s^2, -); sigma_y, sigma_n, sigma_d "
              "standard deviations in N m; kernel sigma_y^2 exp(-1/2 sum (dx/l)^2) + sigma_n^2 delta "
              "on standardised inputs (paper's l = sqrt(2) x ours)")
