"""Threshold-free detection metrics of a per-sample score (issue 9): ROC, AUC, caught at a kept rate.

A score is any real number per sample, larger = more likely perturbed.  Ground truth
labels are 0 (unperturbed), 1 (perturbed) and -1 (ambiguous, left out of every
count, as in :func:`learning.metrics.confusion`).

* :func:`auc`: the area under the ROC curve as the Mann-Whitney U statistic,
  U / (n_pos n_neg) with average ranks for ties (Hanley and McNeil 1982): the
  probability that a random perturbed sample scores above a random unperturbed one
  (ties count one half).  scipy only, no scikit-learn.
* :func:`caught_at_kept`: the threshold that keeps at least ``kept`` of the
  unperturbed samples (score <= threshold) and the share of perturbed samples above it.
* :func:`roc_curve`, :func:`roc_on_grid`: the curve itself, and its true-positive
  rate on a fixed false-positive grid (vertical averaging across datasets).
"""
from __future__ import annotations

import math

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


def caught_at_kept(score, label, kept: float = 0.95) -> tuple[float, float]:
    """(caught, threshold): the share of perturbed samples with score above the
    smallest threshold at which at least ``kept`` of the unperturbed ones have
    score <= threshold.  NaN caught when either class is empty."""
    if not 0.0 < kept <= 1.0:
        raise ValueError(f"kept must be in (0, 1], got {kept}")
    pos, neg = _split(score, label)
    if len(pos) == 0 or len(neg) == 0:
        return float("nan"), float("nan")
    k = max(1, math.ceil(kept * len(neg) - 1e-9))
    thr = float(np.sort(neg)[k - 1])
    return float(np.mean(pos > thr)), thr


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
    """The best true-positive rate at a false-positive rate <= each grid value."""
    fpr, tpr = roc_curve(score, label)
    idx = np.searchsorted(fpr, np.asarray(grid, dtype=float), side="right") - 1
    return np.maximum.accumulate(tpr)[np.clip(idx, 0, None)]
