"""The K-mode fit's switching Kalman filter (learning/sem/ar_filter.py) against the loop it replaced.

``_reference`` is ``engine.ar_disturbance_loglik``'s branch loop as it was before issue 18's speed
work (tuples of branches reduced by generator expressions); the written-out filter must give the
same numbers bit for bit, with one, two (the unrolled path: ``physical_modes.AR_STEP_SD``) and
three one-step variances, with and without weights, in regimes where the nominal probability
underflows to the 1e-300 floor.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from learning.sem import engine as sem

_LOG_2PI = math.log(2.0 * math.pi)


def _reference(r, var, s0_sq, a, q, pi_p, q_weights=None):
    qs = np.atleast_1d(np.asarray(q, float)).tolist()
    qw = [1.0 / len(qs)] * len(qs) if q_weights is None else np.asarray(q_weights, float).tolist()
    rl, vl = np.asarray(r, float).tolist(), np.asarray(var, float).tolist()
    out = [0.0] * len(rl)
    pn, m, P = 1.0, 0.0, float(s0_sq)
    for t, (rt, vt) in enumerate(zip(rl, vl)):
        wc, we = max((1.0 - pn) * pi_p, 1e-300), max(pn * (1.0 - pi_p), 1e-300)
        Se = s0_sq + vt
        br = [(math.log(we) - 0.5 * (_LOG_2PI + math.log(Se) + rt * rt / Se), s0_sq / Se * rt, s0_sq * vt / Se)]
        for qi, wi in zip(qs, qw):
            mc, Pc = a * m, a * a * P + qi
            Sc, ec = Pc + vt, rt - a * m
            br.append((math.log(wc * wi) - 0.5 * (_LOG_2PI + math.log(Sc) + ec * ec / Sc),
                       mc + Pc / Sc * ec, Pc * vt / Sc))
        top = max(b[0] for b in br)
        ps = [math.exp(b[0] - top) for b in br]
        tot = sum(ps)
        lp = top + math.log(tot) - math.log(wc + we)
        out[t] = lp
        m = sum(p * b[1] for p, b in zip(ps, br)) / tot
        P = sum(p * (b[2] + (b[1] - m) ** 2) for p, b in zip(ps, br)) / tot
        ln = -0.5 * (_LOG_2PI + math.log(vt) + rt * rt / vt)
        prior_n = pn * pi_p + (1.0 - pn) * (1.0 - pi_p)
        top = max(ln, lp)
        an, ap = prior_n * math.exp(ln - top), (1.0 - prior_n) * math.exp(lp - top)
        pn = an / (an + ap)
    return np.array(out)


@pytest.mark.parametrize("n_q", [1, 2, 3])
@pytest.mark.parametrize("weighted", [False, True])
def test_bit_for_bit_the_reference_loop(n_q, weighted):
    rng = np.random.default_rng(10 * n_q + weighted)
    for _ in range(40):
        n = int(rng.integers(1, 250))
        r = rng.standard_normal(n) * rng.uniform(0.01, 1.0)
        r[rng.random(n) < 0.3] += rng.uniform(-2.0, 2.0)  # pushes: the perturbed branches win
        var = rng.uniform(1e-4, 0.1, n)
        q = rng.uniform(1e-4, 0.2, n_q)
        qw = rng.dirichlet(np.ones(n_q)) if weighted else None
        args = (r, var, rng.uniform(1e-3, 1.0), rng.uniform(-1.0, 1.0), q, rng.uniform(0.5, 0.999))
        assert np.array_equal(sem.ar_disturbance_loglik(*args, q_weights=qw), _reference(*args, q_weights=qw))


def test_floor_and_a_planted_change():
    """Huge residuals drive P(nominal) to 0 (the 1e-300 floor): still the reference's numbers; and a
    planted change of the step variances moves them (the comparison is not vacuous)."""
    r = np.r_[np.zeros(5), np.full(20, 50.0), np.zeros(5)]
    var = np.full(r.shape, 1e-3)
    got = sem.ar_disturbance_loglik(r, var, 0.5, 0.9, np.square([0.03, 0.3]), 0.95, q_weights=[0.5, 0.5])
    assert np.array_equal(got, _reference(r, var, 0.5, 0.9, np.square([0.03, 0.3]), 0.95, q_weights=[0.5, 0.5]))
    other = sem.ar_disturbance_loglik(r, var, 0.5, 0.9, np.square([0.03, 0.31]), 0.95, q_weights=[0.5, 0.5])
    assert not np.array_equal(got, other)
