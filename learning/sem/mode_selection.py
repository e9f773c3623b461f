"""How many payload modes, and whether a perturbed state: chosen from the fits themselves.

``fit_modes`` is the one fit of K modes (``physical_modes.physical_mode_labels`` from
the generator ``default_rng([seed, K])``) that ``classify_modes`` reports for
``--modes K``; ``select_modes`` (``--modes auto``) makes that same fit for every K in
its candidates and keeps the best by a stated rule:

    the candidate with the lowest BIC (Schwarz 1978) among those whose modes are
    distinct payloads (gravity gains at least ``MIN_GAIN_GAP`` apart, each mode at
    least ``MIN_MODE_SHARE`` of the samples and at least half of them in runs of
    ``MIN_DWELL_SAMPLES``; K = 1 always is).

BIC = -2 log p(tau | Theta_hat) + p log n, the marginal likelihood over all label
sequences from the forward pass of the fitted emissions under the fitted chain's
prior (``sampler.ffbs_k_state``), p = 6 K coefficients + 1 variance (+ 1 stay
probability for K > 1, + 1 sigma_d with the perturbed state).  BIC alone keeps
adding modes that split one payload by the phase of the motion (the basis is not
exact at reversals), hence the distinctness rule; distinctness alone cannot tell a
real third payload from a split one as well as the likelihood can.

``perturbed_evidence`` (``perturbed="auto"``) is the test for the perturbed state: the
BIC of the fitted nominal modes with and without a perturbed state beside them, the
perturbed emission that of ``PhysicalModeEmissions(perturbed=True)`` at the nominal
fit's coefficients and sigma_d profiled over ``SIGMA_D_GRID``; the state is added when
BIC drops by more than ``PERTURBED_MIN_BIC_DROP`` (docs/learning.md, "K modes on the
rig", has the values on push-free and pushed runs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


from . import sampler
from .physical_modes import NOISE_FLOOR, PhysicalModeEmissions, physical_mode_labels

__all__ = ["ModeFit", "fit_modes", "select_modes", "perturbed_evidence", "mode_bic", "long_run_share",
           "MIN_GAIN_GAP", "MIN_MODE_SHARE", "MIN_DWELL_SAMPLES", "CANDIDATES", "SIGMA_D_GRID",
           "PERTURBED_MIN_BIC_DROP", "SELECTION_RULE", "PERTURBED_RULE"]

#: N m: two modes whose gravity gains (m g r) differ by less are one payload (100 g at 0.10 m).
MIN_GAIN_GAP = 0.10
#: the least share of samples a mode must hold to count as a mode.
MIN_MODE_SHARE = 0.05
#: samples (2 s at 20 Hz): a payload stays on at least this long; a mode that holds most
#: of its samples in shorter runs splits one payload by the phase of the motion.
MIN_DWELL_SAMPLES = 40
#: the K that ``--modes auto`` compares.
CANDIDATES = (1, 2, 3, 4)
#: N m: the perturbed state's sigma_d values the evidence test profiles over.
SIGMA_D_GRID = (0.05, 0.1, 0.2, 0.4)
#: BIC units: the least drop that adds the perturbed state.
PERTURBED_MIN_BIC_DROP = 10.0
#: summary.json: how ``--modes auto`` chose.
SELECTION_RULE = ("lowest BIC among the candidates K = 1-4 whose modes are distinct payloads (gravity gains "
                  ">= 0.10 N m apart, each >= 5 % of the samples, half of them in runs >= 2 s); every candidate "
                  "is the fit --modes K makes (same code, seed [seed, K])")
#: summary.json: how the perturbed state was decided.
PERTURBED_RULE = ("added when the BIC of the nominal modes drops by more than 10 with an AR(1) perturbed state "
                  "beside them (sigma_d profiled over 0.05-0.4 N m, one parameter)")


@dataclass(frozen=True)
class ModeFit:
    """One fit of K modes: ``labels`` (n,) and ``membership`` (n, S) over the S = K
    (or 2K product) states of ``physical_mode_labels``, ``model`` its emissions
    (``coef_`` in ascending gravity gain), ``log_likelihood`` log p(tau | Theta_hat)
    (forward pass) and ``bic``."""

    n_modes: int
    perturbed: bool
    labels: np.ndarray
    membership: np.ndarray
    model: PhysicalModeEmissions
    log_likelihood: float
    bic: float

    @property
    def modes(self) -> np.ndarray:
        """(n,) the mode of each sample, perturbed or not (argmax of P(mode))."""
        K = self.n_modes
        m = self.membership[:, :K] + self.membership[:, K:] if self.perturbed else self.membership
        return np.argmax(m, axis=1)

    @property
    def gravity_gains(self) -> list[float]:
        return [float(g) for g in self.model.coef_[:, 1]] if self.n_modes > 1 else []


def _prior(K: int, perturbed: bool, pi: float, pi_perturbed: float):
    if not perturbed:
        return float(pi)
    return sampler.product_transition(pi, K, pi_perturbed, 2) if K > 1 else float(pi_perturbed)


def _log_evidence(ll: np.ndarray, prior) -> float:
    """log sum_w p(tau | w) p(w) of emissions ``ll`` (n, S) (forward pass)."""
    if ll.shape[1] == 1:
        return float(np.sum(ll))
    return float(sampler.ffbs_k_state(ll, prior, np.random.default_rng(0), return_logZ=True)[1])


def mode_bic(X, y, labels: np.ndarray, K: int, *, perturbed: bool, pi: float, pi_perturbed: float = 0.95,
             sigma_d: float | None = None, noise_floor: float | None = None) -> tuple[float, float,
                                                                                     PhysicalModeEmissions]:
    """(log p(tau | Theta_hat), BIC, emissions) of the K-mode emissions refitted on
    ``labels`` (states as ``physical_mode_labels``); ``sigma_d`` fixes the perturbed
    state's (else its moment estimate on the labels), ``noise_floor`` (N m) the
    nominal standard deviation's floor (else the emissions' default)."""
    X, y = np.asarray(X, float), np.asarray(y, float)
    em = PhysicalModeEmissions(X, y, K, perturbed=perturbed, pi_perturbed=pi_perturbed, noise_floor=noise_floor)
    if sigma_d is not None:  # fit() re-estimates it only from perturbed labels
        em.sigma_d = float(sigma_d)
    ll = em.fit(np.asarray(labels), 0, None)
    log_lik = _log_evidence(ll, _prior(K, perturbed, pi, pi_perturbed))
    p = 6 * K + 1 + (1 if K > 1 else 0) + (1 if perturbed else 0)
    return log_lik, -2.0 * log_lik + p * math.log(len(y)), em


def fit_modes(X, y, K: int, *, perturbed: bool, pi: float, seed: int = 0,
              pi_perturbed: float = 0.95) -> ModeFit:
    """The fit of K modes that ``--modes K`` reports (see module doc)."""
    labels, membership, model = physical_mode_labels(X, y, int(K), pi=pi, rng=np.random.default_rng([seed, K]),
                                                     perturbed=perturbed, pi_perturbed=pi_perturbed)
    log_lik, bic, _ = mode_bic(X, y, labels, int(K), perturbed=perturbed, pi=pi, pi_perturbed=pi_perturbed)
    return ModeFit(int(K), bool(perturbed), labels, membership, model, log_lik, bic)


def long_run_share(labels: np.ndarray, K: int, min_run: int = MIN_DWELL_SAMPLES) -> list[float]:
    """Per mode, the share of its samples in runs of at least ``min_run`` samples."""
    labels = np.asarray(labels)
    edges = np.concatenate([[0], np.flatnonzero(np.diff(labels)) + 1, [len(labels)]])
    long_, total = np.zeros(K), np.zeros(K)
    for a, b in zip(edges[:-1], edges[1:]):
        k = int(labels[a])
        total[k] += b - a
        if b - a >= min_run:
            long_[k] += b - a
    return (long_ / np.maximum(total, 1)).tolist()


def _record(fit: ModeFit) -> dict:
    K, modes = fit.n_modes, fit.modes
    gains = fit.gravity_gains
    shares = (np.bincount(modes, minlength=K) / len(modes)).tolist()
    runs = long_run_share(modes, K)
    distinct = K == 1 or (min(np.diff(gains)) >= MIN_GAIN_GAP and min(shares) >= MIN_MODE_SHARE
                          and min(runs) >= 0.5)
    return dict(n_modes=K, perturbed=fit.perturbed, gravity_gains_Nm=gains, shares=shares, long_run_shares=runs,
                log_likelihood=fit.log_likelihood, bic=fit.bic, distinct=bool(distinct))


def select_modes(X, y, candidates=CANDIDATES, *, perturbed: bool, pi: float,
                 seed: int = 0) -> tuple[ModeFit, list[dict]]:
    """``--modes auto``: ``fit_modes`` for every K in ``candidates`` and the one
    ``SELECTION_RULE`` picks.  Returns (that fit, one record per candidate: n_modes,
    gravity_gains_Nm, shares, long_run_shares, log_likelihood, bic, distinct, chosen)."""
    fits = [fit_modes(X, y, K, perturbed=perturbed, pi=pi, seed=seed) for K in candidates]
    records = [_record(f) for f in fits]
    ok = [i for i, r in enumerate(records) if r["distinct"]]
    best = min(ok, key=lambda i: records[i]["bic"]) if ok else int(np.argmin(candidates))
    for i, r in enumerate(records):
        r["chosen"] = i == best
    return fits[best], records


def perturbed_evidence(X, y, fit: ModeFit, *, pi: float, pi_perturbed: float = 0.95) -> dict:
    """``PERTURBED_RULE`` on a nominal ``fit``: its BIC, the BIC with a perturbed state
    beside its modes (every sample nominal in the labels the coefficients are fitted on;
    the perturbed emission at each sigma_d of ``SIGMA_D_GRID``, the best kept), and
    whether the state is added."""
    if fit.perturbed:
        raise ValueError("perturbed_evidence needs the nominal fit (perturbed=False)")
    K = fit.n_modes
    # both with the perturbed model's nominal floor NOISE_FLOOR: a deviation smaller than
    # it is nominal either way, so only push-sized excursions can favour the state (on
    # push-free rig data the residual is heavy-tailed at 0.01 N m, friction at reversals)
    base = mode_bic(X, y, fit.labels, K, perturbed=False, pi=pi, noise_floor=NOISE_FLOOR)[1]
    trials = [(mode_bic(X, y, fit.labels, K, perturbed=True, pi=pi, pi_perturbed=pi_perturbed, sigma_d=s)[1], s)
              for s in SIGMA_D_GRID]
    bic_p, s_best = min(trials)
    drop = base - bic_p
    return dict(added=bool(drop > PERTURBED_MIN_BIC_DROP), bic_nominal=base, bic_perturbed=bic_p,
                bic_drop=drop, sigma_d_Nm=s_best, n_modes_tested=K, rule=PERTURBED_RULE)
