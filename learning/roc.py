"""Threshold-free detection metrics of a per-sample score (issue 9): ROC, AUC, caught at a kept rate.

A score is any real number per sample, larger = more likely perturbed.  Ground truth
labels are 0 (unperturbed), 1 (perturbed) and -1 (ambiguous, left out of every
count, as in :func:`learning.metrics.confusion`).

* :func:`auc`: the area under the ROC curve as the Mann-Whitney U statistic,
  U / (n_pos n_neg) with average ranks for ties (Hanley and McNeil 1982): the
  probability that a random perturbed sample scores above a random unperturbed one
  (ties count one half).  scipy only, no scikit-learn.
* :func:`caught_at_kept`: the ROC curve's true-positive rate at false-positive rate
  1 - ``kept``, interpolated linearly between the curve's points (the randomised
  threshold of Fawcett 2006, sec. 6, so that a score with ties, such as a posterior
  probability that is often exactly 0 or 1, still has a value).
* :func:`roc_curve`, :func:`roc_on_grid`: the curve itself, and its true-positive
  rate on a fixed false-positive grid (vertical averaging across datasets).
"""
from __future__ import annotations


import numpy as np
from scipy.stats import rankdata

__all__ = ["auc", "caught_at_kept", "roc_curve", "roc_on_grid", "FPR_GRID"]

#: False-positive rates at which per-dataset ROC curves are stored and averaged.
FPR_GRID = np.linspace(0.0, 1.0, 51)


def _split(score, label) -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(score, dtype=float)
    t = np.asarray(label)
    if s.shape != t.shape or s.ndim != 1:
        raise ValueError(f"score and label must be 1-D of equal length, got {s.shape} and {t.shape}")
    if not np.all(np.isfinite(s)):
        raise ValueError("score must be finite")
    return s[t == 1], s[t == 0]


def auc(score, label) -> float:
    """Area under the ROC curve (-), NaN when either class is empty."""
    pos, neg = _split(score, label)
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    ranks = rankdata(np.concatenate([pos, neg]))
    u = ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2.0
    return float(u / (len(pos) * len(neg)))


def caught_at_kept(score, label, kept: float = 0.95) -> float:
    """Share of perturbed samples caught when ``kept`` of the unperturbed ones are
    kept: the ROC's true-positive rate at 1 - ``kept``, linearly interpolated (-).
    NaN when either class is empty."""
    if not 0.0 < kept <= 1.0:
        raise ValueError(f"kept must be in (0, 1], got {kept}")
    pos, neg = _split(score, label)
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    fpr, tpr = _upper(*roc_curve(score, label))
    return float(np.interp(1.0 - kept, fpr, tpr))


def roc_curve(score, label) -> tuple[np.ndarray, np.ndarray]:
    """(fpr, tpr) at every distinct threshold, from (0, 0) to (1, 1)."""
    pos, neg = _split(score, label)
    if len(pos) == 0 or len(neg) == 0:
        raise ValueError("an ROC curve needs both perturbed and unperturbed samples")
    thr = np.unique(np.concatenate([pos, neg]))[::-1]
    ps, ns = np.sort(pos), np.sort(neg)
    tpr = 1.0 - np.searchsorted(ps, thr, side="left") / len(ps)
    fpr = 1.0 - np.searchsorted(ns, thr, side="left") / len(ns)
    return np.concatenate([[0.0], fpr]), np.concatenate([[0.0], tpr])


def roc_on_grid(score, label, grid=FPR_GRID) -> np.ndarray:
    """The ROC's true-positive rate at each false-positive rate of ``grid``, linearly
    interpolated between the curve's points (as :func:`caught_at_kept`)."""
    fpr, tpr = _upper(*roc_curve(score, label))
    return np.interp(np.asarray(grid, dtype=float), fpr, tpr)


def _upper(fpr: np.ndarray, tpr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One point per distinct fpr, the highest tpr there (np.interp needs increasing x)."""
    last = np.r_[np.diff(fpr) > 0, True]
    return fpr[last], tpr[last]
