"""The switching Kalman filter of ``engine.ar_disturbance_loglik``, its branch loop written out (speed only).

The K-mode fit with pushes (``classify --modes 3 --perturbed``, n = 1000) runs the filter
236 times, about a quarter of its time (issue 18, cProfile of seed 7601): each step built a
list of (log weight, mean, variance) tuples and reduced it with generator expressions.  Here
the "entered" branch and each "continued" branch are plain floats and lists, and every
floating-point operation is the one of the original in the same order (``max`` keeps the
first largest, the sums are the builtin ``sum`` of the same terms), so every number is the same bit for bit
(tests/learning/test_ar_filter.py checks it against the original loop).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["ar_filter_loglik"]

_LOG_2PI = math.log(2.0 * math.pi)


def _weights(pn: float, pi_p: float) -> tuple[float, float]:
    """The continued and entered branches' prior weights, each at least 1e-300 (the
    original's max(w, 1e-300), NaN kept)."""
    wc, we = (1.0 - pn) * pi_p, pn * (1.0 - pi_p)
    return (1e-300 if 1e-300 > wc else wc), (1e-300 if 1e-300 > we else we)


def ar_filter_loglik(rl: list, vl: list, s0_sq: float, a: float, qs: list, qw: list, pi_p: float) -> np.ndarray:
    """log p(r_t | perturbed at t, r_0..t-1) for residuals ``rl`` and noise variances ``vl``
    (lists), the one-step variances ``qs`` with weights ``qw`` (lists): see
    ``engine.ar_disturbance_loglik``."""
    if len(qs) == 2:
        return _two_steps(rl, vl, s0_sq, a, qs, qw, pi_p)
    log, exp = math.log, math.exp  # local names: a hot loop
    branches = list(zip(qs, qw))
    out = [0.0] * len(rl)
    pn, m, P = 1.0, 0.0, float(s0_sq)  # P(nominal | past); d's collapsed posterior
    for t, (rt, vt) in enumerate(zip(rl, vl)):
        wc, we = _weights(pn, pi_p)
        Se = s0_sq + vt  # the "entered" branch: log weight + log predictive, mean, variance
        l0 = log(we) - 0.5 * (_LOG_2PI + log(Se) + rt * rt / Se)
        m0, P0 = s0_sq / Se * rt, s0_sq * vt / Se
        ls, ms, Ps = [], [], []
        am, aaP = a * m, a * a * P
        for qi, wi in branches:  # each "continued" branch, Kalman-updated
            Pc = aaP + qi
            Sc, ec = Pc + vt, rt - am
            ls.append(log(wc * wi) - 0.5 * (_LOG_2PI + log(Sc) + ec * ec / Sc))
            ms.append(am + Pc / Sc * ec)
            Ps.append(Pc * vt / Sc)
        top = l0
        for li in ls:
            if li > top:
                top = li
        p0 = exp(l0 - top)
        ps = [exp(li - top) for li in ls]
        tot = sum([p0] + ps)  # builtin sum, as the original (compensated from Python 3.12 on)
        lp = top + log(tot) - log(wc + we)  # log p(r_t | perturbed, past)
        out[t] = lp
        m = sum([p0 * m0] + [p * mi for p, mi in zip(ps, ms)]) / tot
        P = sum([p0 * (P0 + (m0 - m) ** 2)] + [p * (Pi + (mi - m) ** 2) for p, mi, Pi in zip(ps, ms, Ps)]) / tot
        ln = -0.5 * (_LOG_2PI + log(vt) + rt * rt / vt)  # the nominal state's filter
        prior_n = pn * pi_p + (1.0 - pn) * (1.0 - pi_p)
        top = ln if not lp > ln else lp  # max(ln, lp)
        an, ap = prior_n * exp(ln - top), (1.0 - prior_n) * exp(lp - top)
        pn = an / (an + ap)
    return np.array(out)


def _two_steps(rl, vl, s0_sq, a, qs, qw, pi_p) -> np.ndarray:
    """``ar_filter_loglik`` for two one-step variances (``physical_modes.AR_STEP_SD``), unrolled."""
    log, exp = math.log, math.exp
    (q1, q2), (w1, w2) = qs, qw
    out = [0.0] * len(rl)
    pn, m, P = 1.0, 0.0, float(s0_sq)
    for t, (rt, vt) in enumerate(zip(rl, vl)):
        wc, we = _weights(pn, pi_p)
        Se = s0_sq + vt
        l0 = log(we) - 0.5 * (_LOG_2PI + log(Se) + rt * rt / Se)
        m0, P0 = s0_sq / Se * rt, s0_sq * vt / Se
        am, aaP = a * m, a * a * P
        ec = rt - am
        Pc1, Pc2 = aaP + q1, aaP + q2
        Sc1, Sc2 = Pc1 + vt, Pc2 + vt
        l1 = log(wc * w1) - 0.5 * (_LOG_2PI + log(Sc1) + ec * ec / Sc1)
        l2 = log(wc * w2) - 0.5 * (_LOG_2PI + log(Sc2) + ec * ec / Sc2)
        m1, m2 = am + Pc1 / Sc1 * ec, am + Pc2 / Sc2 * ec
        top = l0
        if l1 > top:
            top = l1
        if l2 > top:
            top = l2
        p0, p1, p2 = exp(l0 - top), exp(l1 - top), exp(l2 - top)
        tot = sum((p0, p1, p2))
        lp = top + log(tot) - log(wc + we)
        out[t] = lp
        m = sum((p0 * m0, p1 * m1, p2 * m2)) / tot
        P = sum((p0 * (P0 + (m0 - m) ** 2), p1 * (Pc1 * vt / Sc1 + (m1 - m) ** 2),
                 p2 * (Pc2 * vt / Sc2 + (m2 - m) ** 2))) / tot
        ln = -0.5 * (_LOG_2PI + log(vt) + rt * rt / vt)
        prior_n = pn * pi_p + (1.0 - pn) * (1.0 - pi_p)
        top = ln if not lp > ln else lp
        an, ap = prior_n * exp(ln - top), (1.0 - prior_n) * exp(lp - top)
        pn = an / (an + ap)
    return np.array(out)
