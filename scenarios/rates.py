"""The classifier's sampling-rate rules, shared by ``classify`` and ``classify --modes``.

Time constants in seconds so that any sample rate works; a dataset's rate gives the
leave-window-out width and the label prior per sample.
"""
from __future__ import annotations

import numpy as np

from learning import Dataset, DatasetError

__all__ = ["WINDOW_S", "PI_20HZ", "sampling"]

#: The classifier's time constants, in seconds so that any sample rate works: the
#: leave-window-out half width (+-5 samples at 20 Hz) and the label prior's
#: persistence (pi = 0.95 per 20 Hz sample, about one switch per second).
WINDOW_S = 0.25
PI_20HZ = 0.95


def sampling(ds: Dataset) -> dict:
    """Sample period, leave-window-out width and label prior for this dataset's rate.

    Raises DatasetError for non-uniform sampling or too short a record.
    """
    dt = np.diff(ds.t)
    h = float(np.median(dt))
    if np.max(np.abs(dt - h)) > 0.05 * h:
        raise DatasetError(f"dataset time 't' is not uniformly sampled (steps {dt.min():.4g}-{dt.max():.4g} s); "
                           "resample it to a fixed rate first")
    window = max(1, int(round(WINDOW_S / h)))
    n_min = 4 * (2 * window + 1)
    if len(ds.t) < n_min:
        raise DatasetError(f"dataset has {len(ds.t)} samples at {1 / h:.4g} Hz; the classifier needs at least "
                           f"{n_min} ({n_min * h:.1f} s) for its +-{WINDOW_S} s leave-window-out emission")
    return dict(rate_hz=1.0 / h, window_samples=window, pi=float(PI_20HZ ** (20.0 * h)))
