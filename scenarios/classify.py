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

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from threadpoolctl import threadpool_limits

import learning  # a lazy package: the GP and its estimators (scipy) are imported when first used
# the light part of learning (numpy only)
from learning import FEATURE_SETS, Dataset, DatasetError, degenerate_features, load_dataset, make_features

if TYPE_CHECKING:
    from learning import ClassificationResult

from .cli import estimate
from .cli.common import Progress, UsageError, check_seed
from .cli.outdir import final_path
from .cli.registry import scenario_main
from .identify import IdentifyConfig, IdentifyResult, run_identify
from .modes import ModesConfig, ModesResult, run_modes
from .rates import PI_20HZ, WINDOW_S, sampling  # noqa: F401 - re-exported

NAME = "classify"
__all__ = ["NAME", "ClassifyConfig", "ClassifyResult", "run_classify", "main", "PAPER", "FEATURES", "sampling",
           "check_features", "unseen_datasets"]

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
    bad = degenerate_features(ds)
    if bad:
        hint = ("theta_dot has one sign throughout: record motion in both directions"
                if bad == ["sgn_theta_dot"] else "record the identification sweep with the load moving")
        raise DatasetError(f"{what}: {', '.join(bad)} {'is' if len(bad) == 1 else 'are'} constant, nothing for the "
                           f"model to learn from; {hint}")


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
    rows = []
    for seed in seeds:
        ds = run_identify(IdentifyConfig(seed=int(seed), model=model)).dataset
        c = learning.classify(ds, features, seed=0).confusion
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


def run_classify(config: ClassifyConfig | ModesConfig, progress: Progress | None = None) -> ClassifyResult | ModesResult:
    """Classify (and fit) on both feature sets, with baselines and held-out errors; no files.
    A ModesConfig (``sea run classify --modes``) is the payload-mode experiment's run."""
    if isinstance(config, ModesConfig):
        return run_modes(config, progress)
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
        fits[fs] = learning.classify(ds, fs, seed=config.seed, window=rate["window_samples"], pi=rate["pi"],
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
                       rmse_nominal_state=learning.heldout_rmse(fits["nominal"].gp, test, "nominal"),
                       rmse_augmented_state=learning.heldout_rmse(fits["augmented"].gp, test, "augmented"),
                       rmse_single_gp_no_separation=learning.heldout_rmse(single.gp_, test, config.features),
                       rmse_residual_threshold=learning.heldout_rmse(resid.gp_, test, config.features))
    return ClassifyResult(config, ds, source, ident, rate, fits, baselines, heldout, timing)


def _baselines(ds: Dataset, features: str, rate: dict) -> dict:
    X, names = make_features(ds, features), FEATURE_SETS[features]
    with threadpool_limits(1):  # as in DisturbanceSEM: one BLAS thread, same rounding on any machine
        single = learning.SingleGPBaseline(feature_names=names).fit(X, ds.tau)
        resid = learning.ResidualThresholdBaseline(feature_names=names, window=rate["window_samples"]).fit(X, ds.tau)
    return {"single_gp_no_separation": single, "residual_threshold_2.5_sigma": resid}


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
