"""Starting partitions for the K-state samplers (payload modes): deterministic 1-D k-means
of a per-window statistic, and random contiguous segments for restarts."""
from __future__ import annotations

import numpy as np

__all__ = ["kmeans_1d", "random_segments"]


def kmeans_1d(r: np.ndarray, K: int, n_iter: int = 50) -> np.ndarray:
    """Lloyd's k-means on a 1-D array from quantile centres (deterministic)."""
    c = np.quantile(r, (np.arange(K) + 0.5) / K)
    lab = np.zeros(r.shape[0], dtype=np.int64)
    for _ in range(n_iter):
        lab_new = np.argmin(np.abs(r[:, None] - c[None, :]), axis=1)
        for k in range(K):
            if np.any(lab_new == k):
                c[k] = r[lab_new == k].mean()
        if np.array_equal(lab_new, lab):
            break
        lab = lab_new
    return lab


def random_segments(n: int, K: int, window: int, rng: np.random.Generator) -> np.ndarray:
    """Random contiguous segments of 4-16 windows, each given a mode different from
    the previous segment's (restart initialisation)."""
    lab = np.empty(n, dtype=np.int64)
    t, k = 0, int(rng.integers(0, K))
    while t < n:
        L = int(rng.integers(4 * window, 16 * window + 1))
        lab[t:t + L] = k
        t += L
        k = (k + 1 + int(rng.integers(0, K - 1))) % K
    return lab
