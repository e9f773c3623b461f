"""The classify experiment's parts (``scenarios.classify``): the paper's Section VII-A
result to beat, the refusal of a dataset with a constant column, the held-out
unperturbed run, the two baselines on the same data, and claim C1 on identification
runs the defaults were not tuned on (``unseen_datasets``, for ``sea reproduce``)."""
from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

import learning  # a lazy package: the GP and its estimators (scipy) are imported when first used
from learning import FEATURE_SETS, Dataset, DatasetError, degenerate_features, make_features

from ..identify import IdentifyConfig, run_identify

__all__ = ["PAPER", "HELDOUT_SEED_OFFSET", "check_features", "heldout_set", "unseen_datasets", "run_baselines"]

#: The paper's result (Section VII-A), the numbers to beat.
PAPER = dict(unperturbed_kept=192, unperturbed_total=235, perturbed_kept=14, perturbed_total=92,
             unperturbed_kept_rate=192 / 235, perturbed_caught_rate=78 / 92,
             table_I=dict(lengthscale=0.42, sigma_y=0.05, sigma_n=0.14, sigma_d=0.07))
#: The held-out run's seed is the dataset's plus this, so it never repeats a training run.
HELDOUT_SEED_OFFSET = 10_000



def check_features(ds: Dataset, what: str = "the dataset") -> None:
    """Refuse a dataset with a constant input or output column (DatasetError naming it)."""
    bad = degenerate_features(ds)
    if bad:
        hint = ("theta_dot has one sign throughout: record motion in both directions"
                if bad == ["sgn_theta_dot"] else "record the identification sweep with the load moving")
        raise DatasetError(f"{what}: {', '.join(bad)} {'is' if len(bad) == 1 else 'are'} constant, nothing for the "
                           f"model to learn from; {hint}")


def heldout_set(ds: Dataset, config, progress) -> tuple[Dataset | None, str]:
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

    The defaults were tuned on ``scenarios.protocols.tuning.CLASSIFIER_SEEDS``; pass seeds outside them.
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


def run_baselines(ds: Dataset, features: str, rate: dict) -> dict:
    X, names = make_features(ds, features), FEATURE_SETS[features]
    with threadpool_limits(1):  # as in DisturbanceSEM: one BLAS thread, same rounding on any machine
        single = learning.SingleGPBaseline(feature_names=names).fit(X, ds.tau)
        resid = learning.ResidualThresholdBaseline(feature_names=names, window=rate["window_samples"]).fit(X, ds.tau)
    return {"single_gp_no_separation": single, "residual_threshold_2.5_sigma": resid}
