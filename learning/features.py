"""Feature maps from a dataset to GP inputs (paper Sec. IV and VII-B).

``nominal``:   x = [theta (rad), theta_dot (rad/s), theta_ddot (rad/s^2)]
``augmented``: x = [theta, theta_dot, theta_ddot, sgn(theta_dot) (-)]; the sign
feature lets a smooth GP express the Coulomb-friction step (paper Sec. VII-B).

The position is always column 0, which ``GaussianProcess.position_expansion`` relies
on (the passivity storage function is a function of theta alone, paper Sec. VI).
"""
from __future__ import annotations

import numpy as np

from .dataset import Dataset

__all__ = [
    "FEATURE_SETS",
    "FEATURE_UNITS",
    "nominal_features",
    "augmented_features",
    "make_features",
    "degenerate_features",
]

#: A column whose standard deviation is at most this share of its magnitude carries no
#: information for the GP (its standardised scale would be rounding noise: a constant
#: theta once gave a feature scale of 1.3e-15 and a saved model).
DEGENERATE_RTOL = 1e-9

FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "nominal": ("theta", "theta_dot", "theta_ddot"),
    "augmented": ("theta", "theta_dot", "theta_ddot", "sgn_theta_dot"),
}

FEATURE_UNITS: dict[str, str] = {
    "theta": "rad",
    "theta_dot": "rad/s",
    "theta_ddot": "rad/s^2",
    "sgn_theta_dot": "1",
}


def nominal_features(ds: Dataset) -> np.ndarray:
    """Return the (n, 3) array [theta, theta_dot, theta_ddot] (rad, rad/s, rad/s^2)."""
    return np.column_stack([ds.theta, ds.theta_dot, ds.theta_ddot]).astype(np.float64)


def augmented_features(ds: Dataset) -> np.ndarray:
    """Return the (n, 4) array [theta, theta_dot, theta_ddot, sgn(theta_dot)]."""
    return np.column_stack(
        [ds.theta, ds.theta_dot, ds.theta_ddot, np.sign(ds.theta_dot)]
    ).astype(np.float64)


def make_features(ds: Dataset, feature_set: str) -> np.ndarray:
    """Return the feature matrix for ``feature_set`` ("nominal" or "augmented")."""
    if feature_set == "nominal":
        return nominal_features(ds)
    if feature_set == "augmented":
        return augmented_features(ds)
    raise ValueError(
        f"unknown feature_set {feature_set!r}; use one of {sorted(FEATURE_SETS)}"
    )


def degenerate_features(ds: Dataset) -> list[str]:
    """Names of the inputs or the output that are constant (to :data:`DEGENERATE_RTOL`):
    of the augmented features and ``tau``; empty when every column varies."""
    cols = dict(zip(FEATURE_SETS["augmented"], augmented_features(ds).T))
    cols["tau"] = np.asarray(ds.tau, dtype=np.float64)
    out = []
    for name, x in cols.items():
        scale = max(1.0, float(np.max(np.abs(x)))) if x.size else 1.0
        if x.size < 2 or float(np.std(x)) <= DEGENERATE_RTOL * scale:
            out.append(name)
    return out
