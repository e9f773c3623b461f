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

import learning  # a lazy package: the GP and its estimators (scipy) are imported when first used
# the light part of learning (numpy only)
from learning import Dataset, load_dataset

if TYPE_CHECKING:
    from learning import ClassificationResult

from .cli import estimate
from .cli.common import Progress, UsageError, check_seed
from .cli.outdir import final_path
from .cli.registry import scenario_main
from .identify import IdentifyConfig, IdentifyResult, run_identify
from .protocols.classify import check_features, heldout_set, run_baselines
from .protocols.rates import sampling

NAME = "classify"
__all__ = ["NAME", "ClassifyConfig", "ClassifyResult", "run_classify", "main", "FEATURES"]

FEATURES = {"nominal": "model.npz", "augmented": "model_sgn.npz"}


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


def run_classify(config: ClassifyConfig, progress: Progress | None = None) -> ClassifyResult:
    """Classify (and fit) on both feature sets, with baselines and held-out errors; no files.
    (``sea run classify --modes`` builds a ModesConfig, which the registry runs as ``modes``.)"""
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
    baselines = run_baselines(ds, config.features, rate)
    test, kind = heldout_set(ds, config, progress)
    heldout = None
    if test is not None:
        single, resid = baselines["single_gp_no_separation"], baselines["residual_threshold_2.5_sigma"]
        heldout = dict(test_set=kind, samples=len(test.t),
                       rmse_nominal_state=learning.heldout_rmse(fits["nominal"].gp, test, "nominal"),
                       rmse_augmented_state=learning.heldout_rmse(fits["augmented"].gp, test, "augmented"),
                       rmse_single_gp_no_separation=learning.heldout_rmse(single.gp_, test, config.features),
                       rmse_residual_threshold=learning.heldout_rmse(resid.gp_, test, config.features))
    return ClassifyResult(config, ds, source, ident, rate, fits, baselines, heldout, timing)


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
