"""The classifier's sampling-rate rules, shared by ``classify`` and ``modes`` (and the sweep's detection methods).

Time constants in seconds so that any sample rate works; a dataset's rate gives the
leave-window-out width and the label prior per sample.
"""
from __future__ import annotations

import numpy as np

from learning import Dataset, DatasetError
from learning.rates import PI_20HZ, WINDOW_S, prior_per_sample, window_samples

__all__ = ["WINDOW_S", "PI_20HZ", "sampling", "rate_rule"]


def rate_rule(h: float, window_s: float = WINDOW_S, pi: float = PI_20HZ) -> tuple[int, float]:
    """(leave-window-out half width in samples, label prior per sample) at sample period h (s),
    from the time constants: a window of ``window_s`` s, the prior ``pi`` stated at 20 Hz."""
    return window_samples(window_s, h), prior_per_sample(pi, h)


def sampling(ds: Dataset) -> dict:
    """Sample period, leave-window-out width and label prior for this dataset's rate.

    Raises DatasetError for non-uniform sampling or too short a record.
    """
    dt = np.diff(ds.t)
    h = float(np.median(dt))
    if np.max(np.abs(dt - h)) > 0.05 * h:
        raise DatasetError(f"dataset time 't' is not uniformly sampled (steps {dt.min():.4g}-{dt.max():.4g} s); "
                           "resample it to a fixed rate first")
    window, pi = rate_rule(h)
    n_min = 4 * (2 * window + 1)
    if len(ds.t) < n_min:
        raise DatasetError(f"dataset has {len(ds.t)} samples at {1 / h:.4g} Hz; the classifier needs at least "
                           f"{n_min} ({n_min * h:.1f} s) for its +-{WINDOW_S} s leave-window-out emission")
    return dict(rate_hz=1.0 / h, window_samples=window, pi=pi)
