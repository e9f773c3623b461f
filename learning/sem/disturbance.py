"""The disturbance model of the perturbed state (paper Sec. V): emission models for the
SEM's two states on one nominal GP, and the fit of sigma_d."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import fminbound, minimize

from . import sampler
from ..gp.regressor import GaussianProcess
from ..gp.hyperparameters import Hyperparameters
from ..gp.leave_out import leave_window_out
from .mean_model import explicit_mean
from .engine import gauss_loglik
from .correlated import perturbed_column

__all__ = ["NominalDisturbanceEmissions", "WalkDisturbanceEmissions", "fit_sigma_d"]

_LOG_2PI = math.log(2.0 * math.pi)  # as engine.gauss_loglik's


def _gp_record(gp: GaussianProcess) -> tuple:
    return tuple(float(v) for v in gp.lengthscale_), gp.sigma_y_, gp.sigma_n_


def fit_sigma_d(r, var, bounds, current):
    """sigma_d (N m) maximising sum_t log N(r_t; 0, var_t + sigma_d^2) in ``bounds``
    (paper Sec. V-A, with the log-determinant term); ``current`` without residuals."""
    if r.shape[0] == 0:
        return current
    lo, hi = math.log(bounds[0]), math.log(bounds[1])
    rr = r * r

    def nll(log_sd):  # -sum(gauss_loglik(r, v)), v = var + sigma_d^2: the same operations, in place
        v = var + math.exp(2.0 * log_sd)
        t = np.log(v)
        t += _LOG_2PI
        t += np.divide(rr, v, out=v)
        t *= -0.5
        return -float(t.sum())

    # minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3}) without its set-up
    return float(math.exp(fminbound(nll, lo, hi, xtol=1e-3)))


class NominalDisturbanceEmissions:
    """Emission model of paper Sec. V, eq. (22): one nominal GP on the label-0
    samples, the perturbed state (1) adds sigma_d^2 to its leave-window-out variance.

    ``fit_gp(X, y, start, optimise, rng)`` fits the nominal GP; hyperparameters are
    re-optimised while ``iteration < refit_iters``; sigma_d is refitted every
    iteration in ``sd_bounds``. A draw leaving fewer than ``min_nominal`` nominal
    samples is refused.

    Standstill (``moving`` False: |theta_dot| below the standstill speed): the spring
    torque lies anywhere in the static-friction band (the motor winds through it while
    the load is stuck; residuals of 0.3-0.7 N m were seen in the hard regime), not on a
    function of the state. Such a sample says nothing about its label, so the nominal
    GP is trained on the moving nominal samples only, both log-likelihoods of a
    standstill sample are 0 (eq. (22) replaced by a constant: the time prior labels it
    from its neighbours), and sigma_d is fitted on the moving perturbed samples.
    ``moving`` None (every sample moves) is the paper's model.
    """

    n_states = 2
    perturbed_state = 1

    def __init__(self, X, y, fit_gp, hyper: Hyperparameters, sigma_d: float, *,
                 sd_bounds, window: int, refit_iters: int, min_nominal: int, moving=None,
                 basis=None, correlated: bool = False, pi: float = 0.95) -> None:
        self.X, self.y, self.fit_gp = X, y, fit_gp
        self.H = None if basis is None else np.asarray(basis, dtype=float)
        self.hyper, self.sigma_d, self.gp = hyper, float(sigma_d), None
        self.sd_bounds, self.window = sd_bounds, int(window)
        self.refit_iters, self.min_nominal = int(refit_iters), int(min_nominal)
        self.moving = np.ones(len(y), bool) if moving is None else np.asarray(moving, dtype=bool)
        self.correlated, self.pi, self.ar_coef = bool(correlated), float(pi), 0.0

    def _residuals(self, labels, iteration, rng):
        """(r, var) of the moving-nominal GP (leave-window-out), var = inf at standstill."""
        train = (labels == 0) & self.moving
        m0 = explicit_mean(self.H, self.y, train)
        y = self.y - m0
        self.gp = self.fit_gp(self.X[train], y[train], self.hyper,
                              iteration < self.refit_iters, rng)
        self.hyper = self.gp.hyperparameters_
        # standstill samples have emission 0: not predicted (query)
        mu, var = leave_window_out(self.gp, self.X, train, self.window, query=self.moving)
        return y - mu, np.where(self.moving, var, np.inf)

    def fit(self, labels, iteration, rng):
        # an iteration without a refit whose labels and hyperparameters are those of the last one
        # (also without a refit, and whose refactorisation kept the hyperparameters bit for bit) computes
        # what the last one did: the same GP, residuals, sigma_d and emissions; they are reused
        refit = iteration < self.refit_iters or not isinstance(self.hyper, Hyperparameters)
        key = None if refit else (labels.tobytes(), self.hyper.to_log_params().tobytes())
        last = getattr(self, "_last_fit", None)
        if key is not None and last is not None and last[0] == key:
            return last[1].copy()
        r, var = self._residuals(labels, iteration, rng)
        pert = (labels != 0) & self.moving
        sd = self.sigma_d = fit_sigma_d(r[pert], var[pert], self.sd_bounds, self.sigma_d)
        m = self.moving
        ll = np.zeros((r.shape[0], 2))
        ll[m, 0] = gauss_loglik(r[m], var[m])
        if self.correlated:  # the push as a stationary AR(1) (learning.sem.correlated)
            ll[:, 1], self.ar_coef = perturbed_column(r, var, labels, sd, self.pi, True)
        else:
            ll[m, 1] = gauss_loglik(r[m], var[m] + sd * sd)
        fixed_point = (key is not None and isinstance(self.hyper, Hyperparameters)
                       and self.hyper.to_log_params().tobytes() == key[1])
        self._last_fit = (key, ll.copy()) if fixed_point else None
        return ll

    def accept(self, labels) -> bool:
        return int(np.count_nonzero(labels == 0)) >= self.min_nominal

    def parameters(self) -> dict:
        ls, sy, sn = _gp_record(self.gp)
        return {"hyperparameters": {"lengthscale": ls, "sigma_y": sy, "sigma_n": sn},
                "sigma_d": self.sigma_d}


class WalkDisturbanceEmissions(NominalDisturbanceEmissions):
    """The perturbed state as a time-correlated offset instead of white noise: inside a
    perturbed block starting at s, r_t = tau_t - mu_t = d_t + e_t with e_t ~ N(0,
    Sigma_t), d_s ~ N(0, sigma_d^2) and d_t = d_{t-1} + N(0, q^2) (a random walk), d
    integrated out per block (``sampler.walk_block_loglik``); labels drawn exactly by
    ``sampler.ffbs_walk_blocks`` (the model's ``draw``). sigma_d and q maximise the
    perturbed blocks' marginal likelihood (Nelder-Mead in log space, clipped to
    ``sd_bounds`` and ``q_bounds``). Standstill samples as in the parent class."""

    def __init__(self, X, y, fit_gp, hyper, sigma_d, *, q, q_bounds, **kw) -> None:
        super().__init__(X, y, fit_gp, hyper, sigma_d, **kw)
        self.q, self.q_bounds = float(q), q_bounds
        self.r = self.var = None

    def fit(self, labels, iteration, rng):
        self.r, self.var = self._residuals(labels, iteration, rng)
        if np.any(labels == 1):
            self.sigma_d, self.q = self._fit_walk(labels)
        ll0 = np.zeros(self.r.shape[0])
        m = self.moving
        ll0[m] = gauss_loglik(self.r[m], self.var[m])
        ll1 = sampler.walk_block_loglik(self.r, self.var, labels, self.sigma_d, self.q)
        return np.column_stack([ll0, ll1])

    def _fit_walk(self, labels):
        lo = np.log([self.sd_bounds[0], self.q_bounds[0]])
        hi = np.log([self.sd_bounds[1], self.q_bounds[1]])

        def nll(z):
            s0, q = np.exp(np.clip(z, lo, hi))
            return -float(np.sum(sampler.walk_block_loglik(self.r, self.var, labels, s0, q)))
        res = minimize(nll, np.log([self.sigma_d, self.q]), method="Nelder-Mead",
                       options={"xatol": 1e-2, "fatol": 1e-3, "maxiter": 80})
        s0, q = np.exp(np.clip(res.x, lo, hi))
        return float(s0), float(q)

    def draw(self, labels, pi, rng):
        return sampler.ffbs_walk_blocks(self.r, self.var, self.sigma_d, pi, self.q, rng)
