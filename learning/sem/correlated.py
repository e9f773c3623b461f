"""A time-correlated push for the two-state chain: the perturbed state's disturbance as a stationary AR(1).

Paper eq. (22) adds white noise of variance sigma_d^2 to the nominal GP's predictive variance while a
sample is perturbed.  A push is smooth over many 20 Hz samples, so here, within a perturbed block,

    r_t = d_t + e_t,   e_t ~ N(0, var_t)   (the nominal GP's leave-window-out variance, noise included),
    d_t = a d_{t-1} + u_t,   u_t ~ N(0, (1 - a^2) sigma_d^2),   d at a block's first sample ~ N(0, sigma_d^2),

so that d is stationary with variance sigma_d^2 and lag-one correlation a; a = 0 is the white model
exactly.  Given the labels, each block's marginal likelihood is that of a Kalman filter (exact,
``ar_block_loglik``); a is chosen by maximum likelihood on ``AR_GRID`` with sigma_d kept
(``fit_ar``).  With the labels unknown the emission log p(r_t | perturbed at t, r_<t) comes from a
switching Kalman filter with one collapsed Gaussian (GPB1, Bar-Shalom & Li 1993, Sec. 11.6), as the
K-mode path's ``engine.ar_disturbance_loglik`` but with one step variance and standstill samples
(var = inf) carried as prediction steps (``ar_emission``).  Standstill samples contribute 0.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["CORRELATED", "CORRELATED_SCORES", "AR_GRID", "ar_block_loglik", "fit_ar", "ar_emission", "perturbed_column"]

#: ``DisturbanceSEM(disturbance=...)`` values with the AR(1) push: "ar" in the chains, the chain and
#: threshold choices and the final posterior; "ar-final" in the latter three only (white chains).
CORRELATED = ("ar", "ar-final", "ar-post")
#: Of those, the ones whose chain and threshold choices score splits with the AR(1) ("ar-post": the final posterior only).
CORRELATED_SCORES = ("ar", "ar-final")
#: Candidate lag-one correlations of the push, 0 (white, paper eq. (22)) first: ties keep white.
AR_GRID = (0.0, 0.5, 0.8, 0.9, 0.95, 0.98)
_LOG_2PI = math.log(2.0 * math.pi)


def ar_block_loglik(r, var, labels, sigma_d: float, a) -> np.ndarray:
    """sum over the perturbed blocks (``labels`` != 0, runs of consecutive samples) of the exact
    log marginal likelihood of their residuals ``r`` (N m) under the stationary AR(1) above,
    one value per coefficient of ``a`` (array (g,)); samples with var = inf are not observed."""
    a = np.atleast_1d(np.asarray(a, float))
    s2 = float(sigma_d) ** 2
    q = (1.0 - a * a) * s2
    total = np.zeros(a.shape[0])
    m = np.zeros_like(a)
    P = np.full_like(a, s2)
    inside = False
    for rt, vt, lt in zip(np.asarray(r, float).tolist(), np.asarray(var, float).tolist(),
                          np.asarray(labels).tolist()):
        if lt == 0:
            inside = False
            continue
        if inside:  # predict: d_t | r_<t within the block
            m = a * m
            P = a * a * P + q
        else:
            m = np.zeros_like(a)
            P = np.full_like(a, s2)
            inside = True
        if not math.isfinite(vt):
            continue
        S = P + vt
        e = rt - m
        total -= 0.5 * (_LOG_2PI + np.log(S) + e * e / S)
        K = P / S
        m = m + K * e
        P = P * vt / S
    return total


def fit_ar(r, var, labels, sigma_d: float, grid=None) -> float:
    """The coefficient of ``grid`` with the highest ``ar_block_loglik`` (the first on a tie; 0
    without perturbed samples): maximum likelihood of a given sigma_d and labels."""
    grid = AR_GRID if grid is None else grid
    if not np.any(np.asarray(labels) != 0):
        return float(grid[0])
    ll = ar_block_loglik(r, var, labels, sigma_d, np.asarray(grid, float))
    return float(grid[int(np.argmax(ll))])


def ar_emission(r, var, sigma_d: float, a: float, pi: float) -> np.ndarray:
    """log p(r_t | perturbed at t, r_<t) (n,) of the switching filter (module doc), sticky chain of
    stay ``pi``; 0 where var = inf (standstill).  With a = 0 it is log N(r_t; 0, var_t + sigma_d^2)."""
    s2 = float(sigma_d) ** 2
    a = float(a)
    rl, vl = np.asarray(r, float).tolist(), np.asarray(var, float).tolist()
    if a == 0.0:  # white: no state to carry
        v = np.asarray(var, float) + s2
        out = -0.5 * (_LOG_2PI + np.log(v) + np.asarray(r, float) ** 2 / v)
        return np.where(np.isfinite(np.asarray(var, float)), out, 0.0)
    q = (1.0 - a * a) * s2
    log, exp = math.log, math.exp
    out = [0.0] * len(rl)
    pn, m, P = 1.0, 0.0, s2  # P(nominal | past), d's collapsed moments while perturbed
    for t, (rt, vt) in enumerate(zip(rl, vl)):
        wc, we = max((1.0 - pn) * pi, 1e-300), max(pn * (1.0 - pi), 1e-300)
        mc, Pc = a * m, a * a * P + q  # continued branch's prediction; entered: (0, s2)
        prior_n = pn * pi + (1.0 - pn) * (1.0 - pi)
        if not math.isfinite(vt):  # standstill: predict only
            m = (wc * mc) / (wc + we)
            P = (wc * (Pc + (mc - m) ** 2) + we * (s2 + m * m)) / (wc + we)
            pn = prior_n
            continue
        Se, Sc = s2 + vt, Pc + vt
        ec = rt - mc
        le = log(we) - 0.5 * (_LOG_2PI + log(Se) + rt * rt / Se)
        lc = log(wc) - 0.5 * (_LOG_2PI + log(Sc) + ec * ec / Sc)
        top = le if le > lc else lc
        pe, pc = exp(le - top), exp(lc - top)
        tot = pe + pc
        lp = top + log(tot) - log(wc + we)
        out[t] = lp
        me, Pe = s2 / Se * rt, s2 * vt / Se
        m1, P1 = mc + Pc / Sc * ec, Pc * vt / Sc
        m = (pe * me + pc * m1) / tot
        P = (pe * (Pe + (me - m) ** 2) + pc * (P1 + (m1 - m) ** 2)) / tot
        ln = -0.5 * (_LOG_2PI + log(vt) + rt * rt / vt)
        top = ln if ln > lp else lp
        an, ap = prior_n * exp(ln - top), (1.0 - prior_n) * exp(lp - top)
        pn = an / (an + ap)
    return np.array(out)


def perturbed_column(r, var, labels, sigma_d: float, pi: float, correlated: bool) -> tuple[np.ndarray, float]:
    """(log p(r_t | perturbed, ...) (n,), a): white (a = 0, paper eq. (22)) or, when ``correlated``,
    the AR(1) of the module doc with a = ``fit_ar`` on the split ``labels`` (its perturbed samples);
    0 where var = inf."""
    a = fit_ar(r, var, labels, sigma_d) if correlated else 0.0
    return ar_emission(r, var, sigma_d, a, pi), a
