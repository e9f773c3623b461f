"""Every detection method of issue 9 as one call: a per-sample score and labels on a dataset.

Numerics only (no files).  A method takes an identification run (its 20 Hz dataset
and, for the online observers, its 1 kHz trajectory) and returns, per 20 Hz sample,
a score (larger = more likely perturbed) and 0/1 labels at the method's own
operating point:

* ``sem``: the multimodal GP (DisturbanceSEM); score = P(perturbed), the posterior
  marginal from its chains; labels its own.
* ``residual-threshold``, ``single-gp``, ``student-t``: learning/baselines.py.
* ``oracle``: the SEM's model told the true nominal set (``OracleBaseline``; reads the
  dataset's ground-truth ``label``): the ceiling every table shows beside the SEM.
* ``momentum-analytic``, ``momentum-gp``: the generalized-momentum observer
  (controllers/momentum.py) on the measured 1 kHz signals; model = gravity with a
  10 % mass error and a 10 % inertia error, no friction (the data-sheet model of
  ``AnalyticGravity``), or the SEM's learned GP at theta_ddot = 0 with the inertia
  read off the GP's slope in theta_ddot.  Score = mean |r| over each sample's window
  (as the labels use mean |tau_ext|); labels: score above ``momentum_threshold``
  N m when given, else above median + 2.5 robust sigmas (``learning.robust.MAD_TO_STD`` x MAD) of the scores
  (a fixed 0.035 N m, midway between the label thresholds, flags all but 1-2 % of
  the samples with the analytic model: its friction and mass errors alone exceed it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import controllers  # lazy packages: the observer (scipy) and the GPs load when a task runs
import learning
from learning.rates import PI_20HZ, WINDOW_S

from ..protocols.rates import rate_rule
from .spec import METHODS

__all__ = ["METHODS", "Detection", "detect", "SEM_OPTIONS"]

#: Task options passed on to DisturbanceSEM when present.
SEM_OPTIONS = ("n_iter", "burn_in", "threshold_c", "sigma_n_floor", "hyper_max_iter", "standstill_speed",
               "disturbance", "mean", "label_threshold", "select")
#: Robust sigmas of the observers' automatic threshold.
AUTO_C = 2.5


@dataclass(frozen=True)
class Detection:
    """score (n,) larger = more perturbed; labels (n,) 0/1 at the method's operating point."""

    score: np.ndarray
    labels: np.ndarray


def _rate(ds, options: dict) -> tuple[int, float]:
    return rate_rule(float(np.median(np.diff(ds.t))), options.get("window_s", WINDOW_S), options.get("pi", PI_20HZ))


def _sem(ds, options: dict):
    window, pi = _rate(ds, options)
    extra = {k: options[k] for k in SEM_OPTIONS if k in options}
    return learning.classify(ds, options.get("features", "augmented"), seed=int(options.get("sampler_seed", 0)),
                             window=window, pi=pi, **extra)


def _observer_model_gp(gp, features: str):
    """n(theta, theta_dot) = GP(theta, theta_dot, 0[, sgn]) and M = dGP/dtheta_ddot."""
    def cols(th, thd, thdd):
        c = [th, thd, thdd] + ([np.sign(thd)] if features == "augmented" else [])
        return np.column_stack(c)

    X = gp.X_train_
    a = max(float(np.std(X[:, 2])), 1e-3)
    slope = (gp.predict(cols(X[:, 0], X[:, 1], X[:, 2] + a))
             - gp.predict(cols(X[:, 0], X[:, 1], X[:, 2] - a))) / (2 * a)
    return (lambda th, thd: gp.predict(cols(th, thd, np.zeros_like(th)))), float(np.median(slope))


def _momentum(ident, options: dict, model, inertia) -> Detection:
    traj, ds = ident.traj, ident.dataset
    per = int(round(float(np.median(np.diff(ds.t))) / traj.dt))
    gain = {"gain": float(options["momentum_gain"])} if "momentum_gain" in options else {}  # else the observer's
    obs = controllers.MomentumObserver(inertia, model, dt=traj.dt, **gain)
    r = obs.run(traj.theta_meas, traj.theta_dot_meas, traj.tau_meas)
    score = controllers.MomentumObserver.window_mean_abs(r, per)[: ds.n_samples]
    thr = options.get("momentum_threshold")
    if thr is None:
        med = float(np.median(score))
        thr = med + AUTO_C * learning.MAD_TO_STD * float(np.median(np.abs(score - med)))
    return Detection(score, (score > float(thr)).astype(np.int8))


def detect(ident, method: str, options: dict) -> Detection:
    """Run ``method`` on identification run ``ident`` (scenarios.identify.IdentifyResult)."""
    ds = ident.dataset
    features = options.get("features", "augmented")
    names, X = learning.FEATURE_SETS[features], learning.make_features(ds, features)
    window, _ = _rate(ds, options)
    if method == "sem":
        res = _sem(ds, options)
        return Detection(np.asarray(res.membership, float), np.asarray(res.labels, np.int8))
    if method == "oracle":
        o = learning.OracleBaseline(window=window, pi=_rate(ds, options)[1], feature_names=names)
        o = o.fit(X, ds.tau, ds.label)
        return Detection(np.asarray(o.score_, float), np.asarray(o.labels_, np.int8))
    if method in ("residual-threshold", "single-gp", "student-t"):
        b = {"residual-threshold": lambda: learning.ResidualThresholdBaseline(feature_names=names, window=window),
             "single-gp": lambda: learning.SingleGPBaseline(feature_names=names),
             "student-t": lambda: learning.StudentTGPBaseline(feature_names=names)}[method]().fit(X, ds.tau)
        return Detection(np.asarray(b.score_, float), np.asarray(b.labels_, np.int8))
    if method == "momentum-analytic":
        plant, g = ident.plant, 1.0 + controllers.ANALYTIC_MASS_ERROR
        return _momentum(ident, options, lambda th, thd: g * plant["mgr_Nm"] * np.sin(th),
                         g * plant["load_inertia_kgm2"])
    if method == "momentum-gp":
        model, inertia = _observer_model_gp(_sem(ds, options).gp, features)
        if not inertia > 0:  # quasi-static data may not pin the inertia down: fall back to the nominal
            inertia = ident.plant["load_inertia_kgm2"]
        return _momentum(ident, options, model, inertia)
    raise ValueError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
