"""Baselines for perturbation separation on the same data (docs/design.md section 1, C1).

* ``SingleGPBaseline``: one GP on all samples, no perturbed mode (labels all 0);
  comparing its held-out error with the separated model's says what separation buys.
* ``ResidualThresholdBaseline``: one GP on all samples; a sample is flagged perturbed
  when its leave-window-out residual exceeds ``c`` robust standard deviations
  (1.4826 x MAD of the residuals); the returned GP is refitted on the kept samples.

A heavy-tailed (Student-t) likelihood baseline is not implemented.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .gp import GaussianProcess
from .multimodal import leave_window_out, robust_scale

__all__ = ["SingleGPBaseline", "ResidualThresholdBaseline"]


class SingleGPBaseline:
    """One GP on all samples; ``labels_`` all 0 (nothing separated)."""

    def __init__(self, *, feature_names: Sequence[str] | None = None,
                 gp_options: dict | None = None) -> None:
        self.feature_names = feature_names
        self.gp_options = gp_options

    def fit(self, X, y) -> "SingleGPBaseline":
        """Fit one GP to ``X`` (n, d), ``y`` = tau (n,) (N m). Returns self."""
        opts = dict(self.gp_options or {})
        opts.setdefault("feature_names", self.feature_names)
        self.gp_ = GaussianProcess(**opts).fit(X, y)
        n = np.asarray(y).shape[0]
        self.labels_ = np.zeros(n, dtype=np.int8)
        self.membership_ = np.zeros(n)
        return self


class ResidualThresholdBaseline:
    """Flag |leave-window-out residual| > c x robust sigma as perturbed.

    Parameters
    ----------
    c : float
        Threshold in robust standard deviations (default 2.5).
    window : int
        Leave-window-out half width in samples (as in ``DisturbanceSEM``).
    """

    def __init__(self, *, c: float = 2.5, window: int = 5,
                 feature_names: Sequence[str] | None = None,
                 gp_options: dict | None = None) -> None:
        self.c = c
        self.window = window
        self.feature_names = feature_names
        self.gp_options = gp_options

    def fit(self, X, y) -> "ResidualThresholdBaseline":
        """Fit to time-ordered ``X`` (n, d) and ``y`` = tau (n,) (N m). Returns self.

        Attributes: ``labels_``, ``residuals_`` (N m), ``sigma_`` (N m, robust std of
        the residuals), ``gp_all_`` (GP on all samples), ``gp_`` (GP on kept samples).
        """
        if not float(self.c) > 0:
            raise ValueError(f"c must be positive (robust sigmas), got {self.c!r}")
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float)
        opts = dict(self.gp_options or {})
        opts.setdefault("feature_names", self.feature_names)
        gp_all = GaussianProcess(**opts).fit(X, y)
        n = y.shape[0]
        mu, _ = leave_window_out(gp_all, X, np.ones(n, dtype=bool), int(self.window))
        r = y - mu
        sigma = robust_scale(r)
        labels = (np.abs(r - np.median(r)) > float(self.c) * sigma).astype(np.int8)
        keep = labels == 0
        self.gp_all_ = gp_all
        self.gp_ = GaussianProcess(**opts).fit(X[keep], y[keep])
        self.labels_ = labels
        self.membership_ = labels.astype(float)
        self.residuals_ = r
        self.sigma_ = sigma
        return self
