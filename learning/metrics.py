"""Classification and regression metrics against ground truth (paper Sec. VII-A)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dataset import Dataset
from .features import make_features
from .gp.regressor import GaussianProcess

__all__ = ["Confusion", "confusion", "heldout_rmse"]


@dataclass(frozen=True)
class Confusion:
    """Counts in the paper's form (Sec. VII-A: "192 of 235 unperturbed kept").

    "Kept" means predicted nominal (label 0). Ambiguous true labels (-1) are
    excluded from every count.
    """

    unperturbed_kept: int
    unperturbed_total: int
    perturbed_kept: int
    perturbed_total: int

    @property
    def unperturbed_kept_rate(self) -> float:
        """Fraction of truly unperturbed samples kept (NaN if there are none)."""
        return self.unperturbed_kept / self.unperturbed_total if self.unperturbed_total else float("nan")

    @property
    def perturbed_caught_rate(self) -> float:
        """Fraction of truly perturbed samples flagged perturbed (NaN if none)."""
        if not self.perturbed_total:
            return float("nan")
        return (self.perturbed_total - self.perturbed_kept) / self.perturbed_total

    def as_dict(self) -> dict:
        """Integer counts plus both rates, JSON-ready."""
        return {
            "unperturbed_kept": self.unperturbed_kept,
            "unperturbed_total": self.unperturbed_total,
            "perturbed_kept": self.perturbed_kept,
            "perturbed_total": self.perturbed_total,
            "unperturbed_kept_rate": self.unperturbed_kept_rate,
            "perturbed_caught_rate": self.perturbed_caught_rate,
        }


def confusion(labels_pred, labels_true) -> Confusion:
    """Confusion counts of predicted labels (0/1) against true labels (0/1/-1)."""
    p = np.asarray(labels_pred)
    t = np.asarray(labels_true)
    if p.shape != t.shape or p.ndim != 1:
        raise ValueError(
            f"labels_pred and labels_true must be 1-D of equal length, got {p.shape} and {t.shape}"
        )
    if not np.all(np.isin(p, (0, 1))):
        raise ValueError("labels_pred must hold only 0 (nominal) and 1 (perturbed)")
    if not np.all(np.isin(t, (-1, 0, 1))):
        raise ValueError("labels_true must hold only 0, 1 and -1 (ambiguous)")
    u = t == 0
    q = t == 1
    return Confusion(
        unperturbed_kept=int(np.count_nonzero(u & (p == 0))),
        unperturbed_total=int(np.count_nonzero(u)),
        perturbed_kept=int(np.count_nonzero(q & (p == 0))),
        perturbed_total=int(np.count_nonzero(q)),
    )


def heldout_rmse(gp: GaussianProcess, ds_test: Dataset, feature_set: str) -> float:
    """RMS error (N m) of the GP mean against ``tau`` on the unperturbed samples of
    ``ds_test`` (label 0; all samples if the dataset has no labels)."""
    X = make_features(ds_test, feature_set)
    if ds_test.label is None:
        mask = np.ones(ds_test.n_samples, dtype=bool)
    else:
        mask = ds_test.label == 0
    if not np.any(mask):
        raise ValueError("ds_test has no unperturbed (label 0) samples to score on")
    err = gp.predict(X[mask]) - ds_test.tau[mask]
    return float(np.sqrt(np.mean(err * err)))
