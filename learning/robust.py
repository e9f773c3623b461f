"""A standard deviation robust to outliers: the median absolute deviation, scaled.

One constant for every robust scale in the project (the SEM's nominal-noise start, the
payload modes' Huber weights and perturbed-state screen, the detection baselines' automatic
threshold).
"""
from __future__ import annotations

import numpy as np
from scipy.stats import median_abs_deviation

__all__ = ["MAD_TO_STD", "robust_scale"]

#: MAD -> standard deviation of a normal distribution, rounded as the results were
#: computed; scipy's scale="normal" (1/Phi^-1(3/4)) would move them (docs/learning.md).
MAD_TO_STD = 1.4826


def robust_scale(r: np.ndarray) -> float:
    """``MAD_TO_STD`` x median absolute deviation (``scipy.stats.median_abs_deviation``):
    a standard-deviation estimate robust to outliers, in the unit of ``r``."""
    return float(MAD_TO_STD * median_abs_deviation(np.asarray(r, dtype=float)))
