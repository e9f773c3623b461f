"""The SE-ARD kernel hyperparameters as one immutable value (``Hyperparameters``).

The optimiser works on the log vector theta = [log l_1 .. log l_d, log sigma_y,
log sigma_n] (standardised units, R&W convention, see ``learning.gp.kernels``); this
module is the only place that knows that layout. Everything else converts with
``Hyperparameters.from_log_params`` / ``to_log_params`` or ``split_log_params``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..features import FEATURE_UNITS

__all__ = ["Hyperparameters", "split_log_params"]


def split_log_params(log_params) -> tuple[np.ndarray, float, float]:
    """(log l (d,), log sigma_y, log sigma_n) of a log vector of length d + 2."""
    p = np.asarray(log_params, dtype=float)
    if p.ndim != 1 or p.shape[0] < 3:
        raise ValueError(
            f"log_params must be 1-D [log l_1..log l_d, log sigma_y, log sigma_n] with "
            f"d >= 1, got shape {p.shape}"
        )
    d = p.shape[0] - 2
    return p[:d], p[d], p[d + 1]


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Hyperparameters:
    """SE-ARD hyperparameters in standardised units (R&W convention).

    ``lengthscale`` (d,) read-only array: length scale l_j in units of the training
    std of input j (that input's physical unit is ``units[j]``); ``sigma_y``,
    ``sigma_n``: signal and noise STANDARD DEVIATIONS in units of the training std
    of tau; ``feature_names`` and ``units`` one per input column (``units`` default
    to each name's ``FEATURE_UNITS`` entry, "feature unit" if unknown). Physical values
    are l_j x_scale_j and sigma y_scale (see ``GaussianProcess.hyperparameters``).

    ``to_log_params()`` is the exact inverse of ``from_log_params()`` (the log
    vector given there is kept), so a fitted GP's state round-trips bit for bit.
    """

    lengthscale: np.ndarray
    sigma_y: float
    sigma_n: float
    feature_names: tuple[str, ...]
    units: tuple[str, ...] | None = None
    _log_params: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        ls = _frozen(np.array(self.lengthscale, dtype=float).reshape(-1))
        names = tuple(map(str, self.feature_names))
        units = (tuple(FEATURE_UNITS.get(n, "feature unit") for n in names)
                 if self.units is None else tuple(map(str, self.units)))
        if not (len(names) == len(units) == ls.shape[0] >= 1):
            raise ValueError(
                f"need one feature name and one unit per length scale: {ls.shape[0]} "
                f"length scales, {len(names)} names, {len(units)} units"
            )
        vals = np.concatenate([ls, [float(self.sigma_y), float(self.sigma_n)]])
        if not (np.isfinite(vals).all() and (vals > 0).all()):  # ndarray methods: ~100 per SEM fit
            raise ValueError(
                f"lengthscale, sigma_y and sigma_n must be positive and finite, got "
                f"lengthscale={ls.tolist()}, sigma_y={self.sigma_y!r}, sigma_n={self.sigma_n!r}"
            )
        for name, value in (("lengthscale", ls), ("sigma_y", float(self.sigma_y)),
                            ("sigma_n", float(self.sigma_n)), ("feature_names", names),
                            ("units", units), ("_log_params", _frozen(np.log(vals)))):
            object.__setattr__(self, name, value)

    def __eq__(self, other) -> bool:
        if not isinstance(other, Hyperparameters):
            return NotImplemented
        return (np.array_equal(self.lengthscale, other.lengthscale)
                and (self.sigma_y, self.sigma_n, self.feature_names, self.units)
                == (other.sigma_y, other.sigma_n, other.feature_names, other.units))

    __hash__ = None  # holds an array: compared by value, not hashable

    @property
    def n_features(self) -> int:
        """Number of input columns d."""
        return int(self.lengthscale.shape[0])

    @classmethod
    def from_log_params(cls, log_params, feature_names: Sequence[str] | None = None,
                        units: Sequence[str] | None = None) -> "Hyperparameters":
        """From theta = [log l_1..log l_d, log sigma_y, log sigma_n] (length d + 2).

        ``feature_names`` default to x0..x{d-1}; ``units`` as in the constructor.
        """
        log_l, log_sy, log_sn = split_log_params(log_params)
        d = log_l.shape[0]
        names = tuple(f"x{j}" for j in range(d)) if feature_names is None else tuple(feature_names)
        hp = cls(lengthscale=np.exp(log_l), sigma_y=float(np.exp(log_sy)),
                 sigma_n=float(np.exp(log_sn)), feature_names=names, units=units)
        # keep the given log vector: exp then log need not give it back bit for bit
        object.__setattr__(hp, "_log_params", _frozen(np.array(log_params, dtype=float)))
        return hp

    def to_log_params(self) -> np.ndarray:
        """theta = [log l_1..log l_d, log sigma_y, log sigma_n] (a new writable array)."""
        return self._log_params.copy()

    def rescaled(self, x_factor, y_factor: float) -> "Hyperparameters":
        """The same kernel for inputs and outputs standardised by other scales.

        With l_j in units of std_j and sigma in units of std(y), expressing them in
        units of new stds gives l_j x_factor_j and sigma y_factor, where x_factor =
        old x std / new x std (d,) and y_factor = old y std / new y std (computed
        in log space).
        """
        lp = self.to_log_params()
        d = self.n_features
        lp[:d] += np.log(x_factor)
        lp[d:] += math.log(y_factor)
        return Hyperparameters.from_log_params(lp, self.feature_names, self.units)

    def as_kwargs(self) -> dict:
        """``lengthscale``, ``sigma_y``, ``sigma_n`` as ``GaussianProcess`` keyword arguments."""
        return {"lengthscale": self.lengthscale, "sigma_y": self.sigma_y, "sigma_n": self.sigma_n}


def summary(gp) -> dict:
    """A fitted GP's hyperparameters in standardised and physical units, JSON-ready, with the
    convention spelled out (R&W's l; the paper's l = sqrt(2) l)."""
    ls_phys = gp.lengthscale_ * gp.x_scale_
    return {
        "convention": (
            "k = sigma_y^2 exp(-1/2 sum_j (x_j - x'_j)^2 / l_j^2) + sigma_n^2 delta "
            "(R&W); sigma_y, sigma_n are standard deviations; 'standardised' is in "
            "units of the training std of each input / of tau; paper l = sqrt(2) l"
        ),
        "lengthscale": [
            {
                "feature": name,
                "standardised": float(gp.lengthscale_[j]),
                "physical": float(ls_phys[j]),
                "paper_convention_physical": float(math.sqrt(2.0) * ls_phys[j]),
                "unit": gp.hyperparameters_.units[j],
            }
            for j, name in enumerate(gp.feature_names_)
        ],
        "sigma_y": {
            "standardised": gp.sigma_y_,
            "physical": gp.sigma_y_ * gp.y_scale_,
            "unit": "N m",
        },
        "sigma_n": {
            "standardised": gp.sigma_n_,
            "physical": gp.sigma_n_ * gp.y_scale_,
            "unit": "N m",
        },
        "x_mean": gp.x_mean_.tolist(),
        "x_scale": gp.x_scale_.tolist(),
        "y_mean": gp.y_mean_,
        "y_scale": gp.y_scale_,
    }
