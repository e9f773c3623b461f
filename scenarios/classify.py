"""``sea run classify``: separate perturbed samples and fit the inverse dynamics
(paper Sections IV-V, VII-A/B; docs/design.md sections 1 and 4).

Without ``--dataset`` it runs ``identify`` first.  Fits the multimodal GP
(disturbance model, Stochastic EM) on the nominal state (theta, theta_dot,
theta_ddot) and on the augmented state (+ sgn(theta_dot)), writes both models
(``model.npz``, ``model_sgn.npz``), the confusion matrix against ground truth when
the dataset has labels, the baselines on the same data, held-out torque error with
and without the sgn feature, figures (paper Figs. 5, 6, 7) and ``recording.rrd``.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

# the light part of learning (numpy only); the GP and its estimators are imported where used
from learning import FEATURE_SETS, Dataset, DatasetError, load_dataset, make_features

if TYPE_CHECKING:  # annotations only; imported where used, so that parsing input stays light
    from learning import ClassificationResult

from . import identify as identify_scenario
from . import modes as modes_scenario
from .cli import estimate
from .cli.registry import scenario_main
from .cli.common import Progress, UsageError, add_allow_large_argument, check_seed, prepare_out_dir, save_figure, versions, write_json
from .cli.outdir import final_path
from .identify import IdentifyConfig, IdentifyResult, run_identify
from .rates import PI_20HZ, WINDOW_S, sampling  # noqa: F401 - re-exported

NAME = "classify"
__all__ = ["NAME", "ClassifyConfig", "ClassifyResult", "run_classify", "present", "config_from_args",
           "add_arguments", "RUN", "main", "PAPER", "sampling", "check_features", "unseen_datasets"]

#: The paper's result (Section VII-A), the numbers to beat.
PAPER = dict(unperturbed_kept=192, unperturbed_total=235, perturbed_kept=14, perturbed_total=92,
             unperturbed_kept_rate=192 / 235, perturbed_caught_rate=78 / 92,
             table_I=dict(lengthscale=0.42, sigma_y=0.05, sigma_n=0.14, sigma_d=0.07))
FEATURES = {"nominal": "model.npz", "augmented": "model_sgn.npz"}
#: The held-out run's seed is the dataset's plus this, so it never repeats a training run.
HELDOUT_SEED_OFFSET = 10_000


@dataclass(frozen=True)
class ClassifyConfig:
    """seed : the sampler's (and, without a dataset, the identification run's) seed;
    dataset : a dataset file of docs/design.md section 5, or None to run identify
    first; features : the state whose classification is the headline; model : MJCF
    file for the identification and held-out runs (None: default)."""

    seed: int = 0
    dataset: Path | None = None
    features: str = "augmented"
    model: Path | None = None
    allow_large: bool = False
    select: str | None = None  # learning.separation.SELECT: options chosen from the data (learning.sem.selection)

    def __post_init__(self):
        check_seed(self.seed)
        if self.features not in FEATURES:
            raise UsageError(f"--features must be one of {', '.join(FEATURES)}, got {self.features!r}")
        if self.select not in (None, "standstill", "auto"):
            raise UsageError(f"--select must be standstill or auto, got {self.select!r}")
        if self.dataset is not None:
            ds = load_dataset(self.dataset)  # a bad dataset is refused before anything runs (DatasetError)
            check_features(ds, f"--dataset {str(self.dataset)!r}")
            # the exact GP: O(n^2) memory, O(n^2)-O(n^3) time; past the limits only with --allow-large
            estimate.check(estimate.classify_estimate(len(ds.t), f"--dataset {str(self.dataset)!r}"),
                           self.allow_large)


@dataclass(frozen=True)
class ClassifyResult:
    """Both feature sets' fits on one dataset, the baselines, held-out errors (N m)."""

    config: ClassifyConfig
    dataset: Dataset = field(repr=False)
    source: str
    identify: IdentifyResult | None = field(repr=False)
    rate: dict
    fits: dict[str, ClassificationResult] = field(repr=False)
    baselines: dict = field(repr=False)
    heldout: dict | None
    timing: dict

    @property
    def head(self) -> ClassificationResult:
        """The fit on the headline feature set."""
        return self.fits[self.config.features]


def check_features(ds: Dataset, what: str = "the dataset") -> None:
    """Refuse a dataset with a constant input or output column (DatasetError naming it)."""
    from learning import degenerate_features

    bad = degenerate_features(ds)
    if bad:
        hint = ("theta_dot has one sign throughout: record motion in both directions"
                if bad == ["sgn_theta_dot"] else "record the identification sweep with the load moving")
        raise DatasetError(f"{what}: {', '.join(bad)} {'is' if len(bad) == 1 else 'are'} constant, nothing for the "
                           f"model to learn from; {hint}")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", type=Path, default=None,
                   help="a dataset .npz of the contract in docs/design.md section 5 (default: run identify first)")
    p.add_argument("--features", choices=tuple(FEATURES), default="augmented",
                   help="state whose classification is the headline result (default augmented: "
                        "sgn(theta_dot) lets the GP follow Coulomb friction, paper VI-B)")
    # the payload-mode experiment under this command's name (scenarios.modes: sea run modes)
    modes_scenario.add_mode_arguments(p, default=None)
    p.add_argument("--select", choices=("standstill", "auto"), default=None,
                   help="choose the SEM's options from the data by their held-out predictive likelihood "
                        "(learning.sem.selection; summary.json 'selection'): standstill, or auto (also the explicit mean)")
    add_allow_large_argument(p)


def _heldout_set(ds: Dataset, config: ClassifyConfig, progress) -> tuple[Dataset | None, str]:
    """An unperturbed test set the model never saw: a fresh clean simulator run when the
    data came from this testbed, none otherwise (the dataset is all we have)."""
    if ds.meta.get("source") != "sea-testbed identify":
        return None, "none: the dataset did not come from this testbed"
    d = IdentifyConfig()
    cfg = IdentifyConfig(seed=int(ds.meta.get("seed", config.seed)) + HELDOUT_SEED_OFFSET, perturb=False,
                         duration=float(ds.meta.get("duration_s", d.duration)),
                         passes=int(ds.meta.get("passes", d.passes)),
                         amplitude=float(ds.meta.get("amplitude_rad", d.amplitude)), model=config.model,
                         allow_large=config.allow_large)
    stage = progress.stage("classify: held-out identification") if progress is not None else None
    return (run_identify(cfg, stage).dataset,
            f"independent unperturbed identification run (seed + {HELDOUT_SEED_OFFSET})")


def unseen_datasets(seeds, *, features: str = "augmented", model=None, progress=None) -> dict:
    """Claim C1 on identification runs the learner's defaults were not tuned on.

    The defaults were tuned on ``scenarios.tuning.CLASSIFIER_SEEDS``; pass seeds outside them.
    Returns per-seed confusion counts and the mean, min and max of both rates.
    """
    from learning import classify

    rows = []
    for seed in seeds:
        ds = run_identify(IdentifyConfig(seed=int(seed), model=model)).dataset
        c = classify(ds, features, seed=0).confusion
        rows.append(dict(seed=int(seed), **c.as_dict()))
        if progress is not None:
            progress.note(f"classify unseen seed {seed}: kept {c.unperturbed_kept}/{c.unperturbed_total}, "
                          f"caught {c.perturbed_total - c.perturbed_kept}/{c.perturbed_total}")
    kept = np.array([r["unperturbed_kept_rate"] for r in rows])
    caught = np.array([r["perturbed_caught_rate"] for r in rows])
    beat = (kept > PAPER["unperturbed_kept_rate"]) & (caught > PAPER["perturbed_caught_rate"])
    return dict(features=features, seeds=[int(x) for x in seeds], per_seed=rows,
                kept_rate=dict(mean=float(kept.mean()), min=float(kept.min()), max=float(kept.max())),
                caught_rate=dict(mean=float(caught.mean()), min=float(caught.min()), max=float(caught.max())),
                datasets_beating_paper_on_both=int(beat.sum()))


def _fig5(ds: Dataset, res, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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


def _fig_model(ds: Dataset, res, title: str, path: Path):
    """The regressed model over theta at constant velocities (paper Figs. 6 and 7)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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


def _record(path: Path, ds: Dataset, res, seed: int):
    from .report.recording import Recording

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


def run_classify(config: ClassifyConfig, progress: Progress | None = None) -> ClassifyResult:
    """Classify (and fit) on both feature sets, with baselines and held-out errors; no files."""
    from learning import classify, heldout_rmse

    ident = None
    if config.dataset is not None:
        ds, source = load_dataset(config.dataset), final_path(config.dataset)  # DatasetError names the problem
    else:
        if progress is not None:
            progress.note("no --dataset: running identify first")
        ident = run_identify(IdentifyConfig(seed=config.seed, model=config.model),
                             progress.stage("identify: simulating") if progress is not None else None)
        ds, source = ident.dataset, "identify/dataset.npz"
    check_features(ds, source)
    rate = sampling(ds)
    fits, timing = {}, {}
    for fs in FEATURES:
        t0 = time.perf_counter()
        fits[fs] = classify(ds, fs, seed=config.seed, window=rate["window_samples"], pi=rate["pi"],
                            select=config.select)
        timing[fs] = time.perf_counter() - t0
        c = fits[fs].confusion
        if c is not None and progress is not None:
            progress.note(f"classify {fs:>9}: kept {c.unperturbed_kept}/{c.unperturbed_total}, "
                          f"caught {c.perturbed_total - c.perturbed_kept}/{c.perturbed_total} ({timing[fs]:.1f} s)")
    baselines = _baselines(ds, config.features, rate)
    test, kind = _heldout_set(ds, config, progress)
    heldout = None
    if test is not None:
        single, resid = baselines["single_gp_no_separation"], baselines["residual_threshold_2.5_sigma"]
        heldout = dict(test_set=kind, samples=len(test.t),
                       rmse_nominal_state=heldout_rmse(fits["nominal"].gp, test, "nominal"),
                       rmse_augmented_state=heldout_rmse(fits["augmented"].gp, test, "augmented"),
                       rmse_single_gp_no_separation=heldout_rmse(single.gp_, test, config.features),
                       rmse_residual_threshold=heldout_rmse(resid.gp_, test, config.features))
    return ClassifyResult(config, ds, source, ident, rate, fits, baselines, heldout, timing)


def _baselines(ds: Dataset, features: str, rate: dict) -> dict:
    from threadpoolctl import threadpool_limits

    from learning import ResidualThresholdBaseline, SingleGPBaseline

    X, names = make_features(ds, features), FEATURE_SETS[features]
    with threadpool_limits(1):  # as in DisturbanceSEM: one BLAS thread, same rounding on any machine
        single = SingleGPBaseline(feature_names=names).fit(X, ds.tau)
        resid = ResidualThresholdBaseline(feature_names=names, window=rate["window_samples"]).fit(X, ds.tau)
    return {"single_gp_no_separation": single, "residual_threshold_2.5_sigma": resid}


def _hyperparameter_summary(head: ClassificationResult, features: str) -> dict:
    hp = head.hyperparameters
    return dict(
        lengthscale=[l_["physical"] for l_ in hp["lengthscale"]],
        sigma_y=hp["sigma_y"]["physical"], sigma_n=hp["sigma_n"]["physical"], sigma_d=hp["sigma_d"]["physical"],
        feature_names=list(FEATURE_SETS[features]), detail=hp,
        units="lengthscale in each feature's unit (rad, rad/s, rad/s^2, -); sigma_y, sigma_n, sigma_d "
              "standard deviations in N m; kernel sigma_y^2 exp(-1/2 sum (dx/l)^2) + sigma_n^2 delta "
              "on standardised inputs (paper's l = sqrt(2) x ours)")


def present(result: ClassifyResult, out: Path, progress: Progress | None = None) -> dict:
    """Write the model files, Figs. 5-7, recording.rrd and summary.json (and, when
    identify ran first, its files under ``out/identify``); returns the summary."""
    if isinstance(result, modes_scenario.ModesResult):  # classify --modes
        return modes_scenario.present(result, out, progress)
    from learning import confusion, save_model

    cfg, ds, head = result.config, result.dataset, result.head
    source = result.source
    if result.identify is not None:
        identify_scenario.present(result.identify, prepare_out_dir(out / "identify"), progress)
        source = final_path(out / "identify" / "dataset.npz")
    for fs, r in result.fits.items():
        save_model(out / FEATURES[fs], r.gp, extra=dict(feature_set=fs, dataset=source))
    _fig5(ds, head, out / "fig5_classification.png")
    _fig_model(ds, result.fits["nominal"],
               "Regressed model, nominal state x = [theta, theta_dot, theta_ddot] (paper Fig. 6)",
               out / "fig6_model_nominal.png")
    _fig_model(ds, result.fits["augmented"],
               "Regressed model, augmented state x = [theta, theta_dot, theta_ddot, sgn(theta_dot)] (paper Fig. 7)",
               out / "fig7_model_augmented.png")
    _record(out / "recording.rrd", ds, head, cfg.seed)
    modes_scenario.write_labels(out / "labels.npz", head.labels, head.membership)

    def conf_dict(labels):
        return None if ds.label is None else confusion(labels, ds.label).as_dict()

    summary = dict(
        scenario=NAME, seed=cfg.seed, dataset=source, samples=len(ds.t), features=cfg.features,
        sampling=result.rate, confusion=conf_dict(head.labels),
        label_thresholds_Nm=ds.meta.get("label_thresholds_Nm", "not stated by the dataset"),
        ambiguous_samples_left_out=None if ds.label is None else int(np.sum(ds.label == -1)),
        confusion_by_features={fs: conf_dict(r.labels) for fs, r in result.fits.items()},
        hyperparameters=_hyperparameter_summary(head, cfg.features),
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


def config_from_args(args: argparse.Namespace) -> ClassifyConfig | modes_scenario.ModesConfig:
    """ClassifyConfig; with --modes the payload-mode experiment's config (``sea run modes``)."""
    if getattr(args, "modes", None) is not None:
        if getattr(args, "select", None) is not None:
            raise UsageError("--select chooses the SEM's options; the payload modes (--modes) have none to choose")
        return modes_scenario.config_from_args(args)
    if getattr(args, "perturbed", False):
        raise UsageError("--perturbed adds a perturbed state to --modes; without --modes the classifier "
                         "separates perturbed samples anyway")
    return ClassifyConfig(seed=args.seed, dataset=args.dataset, features=getattr(args, "features", "augmented"),
                          model=args.model, allow_large=getattr(args, "allow_large", False),
                          select=getattr(args, "select", None))


def _run(config, progress: Progress | None = None):
    """The run ``sea run classify`` asks for: the classification, or with --modes the modes'."""
    if isinstance(config, modes_scenario.ModesConfig):
        return modes_scenario.run_modes(config, progress)
    return run_classify(config, progress)


RUN = _run


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
