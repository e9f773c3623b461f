"""Separation with one label per sample on two joints (learning/sem/vector_separation.py,
issue 21 item 3d): the vector emission against scipy's multivariate normal, the disturbance
covariance recovered from planted residuals, and planted runs of a two-link plant that the
separation must catch, pass, or leave alone at a joint's standstill."""
import numpy as np
import pytest
from scipy.stats import multivariate_normal

from learning import VectorOracle, VectorSeparation
from learning.sem.vector_separation import fit_disturbance_covariance, joint_features, vector_loglik

from .test_gradient_field import gravity

FS = 20.0


def _rotation(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _run(seed=0, *, pushes=True, duration=30.0, stuck=None):
    """(X, tau (N, 2), label (N,)): the joints on incommensurate sines (1 rad, periods 7 s
    and 7 sqrt 2 s), gravity of the two-link closed form, Coulomb 0.1 / 0.05 N m and viscous
    0.02 N m s/rad friction, 0.01 N m noise; pushes of 0.6-1.5 s, 0.15-0.6 N m along a random
    joint-space direction.  ``stuck`` (start, stop) s: joint 2 held still there, its torque
    anywhere in a +-0.1 N m stiction band (a random walk), and no pushes."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * FS)) / FS
    w = 2 * np.pi / np.array([7.0, 7.0 * np.sqrt(2)])
    q = np.sin(np.outer(t, w))
    qd, qdd = np.cos(np.outer(t, w)) * w, -q * w * w
    if stuck is not None:
        band = (t >= stuck[0]) & (t < stuck[1])
        q[band, 1], qd[band, 1], qdd[band, 1] = q[band, 1][0], 0.0, 0.0
    tau = gravity(q) + np.array([0.1, 0.05]) * np.tanh(qd / 0.05) + 0.02 * qd + 0.01 * rng.standard_normal(q.shape)
    label = np.zeros(t.size)
    if stuck is not None:
        tau[band, 1] += np.clip(np.cumsum(rng.normal(0, 0.02, band.sum())), -0.1, 0.1)
    start = 2.0
    while pushes and start < duration - 2.0:
        length = rng.uniform(0.6, 1.5)
        span = (t >= start) & (t < start + length)
        u = _rotation(rng.uniform(0, 360)) @ [1.0, 0.0]
        tau[span] += rng.uniform(0.15, 0.6) * np.sin(np.pi * (t[span] - start) / length)[:, None] ** 0.5 * u
        label[span] = 1.0
        start += length + rng.uniform(2.0, 4.0)
    return joint_features(q, qd, qdd), tau, label


def _rates(est, label):
    flagged = est.labels_.astype(bool)
    return 1.0 - flagged[label == 0].mean(), flagged[label == 1].mean()


def test_the_emission_is_scipys_multivariate_normal_over_the_moving_joints():
    rng = np.random.default_rng(0)
    R, V = rng.normal(0, 0.2, (40, 2)), rng.uniform(0.001, 0.05, (40, 2))
    V[5:10, 0] = np.inf  # joint 1 at standstill: its component marginalised
    V[10:12] = np.inf    # no joint moves: no evidence
    S = _rotation(25) @ np.diag([0.09, 0.004]) @ _rotation(25).T
    got = vector_loglik(R, V, S)
    for t in range(40):
        A = np.flatnonzero(np.isfinite(V[t]))
        want = multivariate_normal(np.zeros(A.size), S[np.ix_(A, A)] + np.diag(V[t, A])).logpdf(R[t, A]) if A.size else 0.0
        assert got[t] == pytest.approx(want, abs=1e-10)


def test_the_disturbance_covariance_is_recovered_with_its_direction():
    """Planted: 3000 residuals of N(0, diag(V_t) + S), S with spreads 0.3 and 0.05 N m along
    axes turned 30 degrees: the fit's spreads within 5 %, its principal axis within 3 degrees."""
    rng = np.random.default_rng(1)
    S = _rotation(30) @ np.diag([0.3 ** 2, 0.05 ** 2]) @ _rotation(30).T
    V = rng.uniform(1e-4, 4e-4, (3000, 2))
    R = np.array([rng.multivariate_normal([0, 0], S + np.diag(v)) for v in V])
    got = fit_disturbance_covariance(R, V, [0.1, 0.1])
    (lo, hi), vecs = np.linalg.eigh(got)
    assert np.sqrt([hi, lo]) == pytest.approx([0.3, 0.05], rel=0.05)
    angle = np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])) % 180
    assert angle == pytest.approx(30, abs=3)


@pytest.mark.parametrize("seed", [0, 1])
def test_planted_pushes_are_caught_and_the_rest_kept(seed):
    X, tau, label = _run(seed)
    sem = VectorSeparation().fit(X, tau)
    kept, caught = _rates(sem, label)
    assert kept >= 0.95 and caught >= 0.90, (kept, caught)
    oracle = VectorOracle().fit(X, tau, label)
    assert min(_rates(oracle, label)) >= 0.90
    # the pushes' spread: 0.15-0.6 N m peaks along random directions, about 0.25 N m per joint
    assert np.all((0.08 < np.sqrt(np.diag(sem.sigma_d_))) & (np.sqrt(np.diag(sem.sigma_d_)) < 0.6))


def test_a_run_without_pushes_is_left_nominal():
    X, tau, label = _run(2, pushes=False)
    assert VectorSeparation().fit(X, tau).labels_.mean() <= 0.02


def test_a_joint_at_standstill_says_nothing_of_the_label():
    """Joint 2 held still for 6 s with its torque wandering in the stiction band: with the
    per-joint standstill rule nothing there is flagged; counting the stuck joint's torque
    (standstill_speed None) flags it, which is why the rule is there."""
    X, tau, label = _run(3, pushes=False, stuck=(10.0, 16.0))
    band = (np.arange(tau.shape[0]) / FS >= 10.0) & (np.arange(tau.shape[0]) / FS < 16.0)
    with_rule = VectorSeparation().fit(X, tau)
    assert with_rule.labels_[band].mean() <= 0.05 and not with_rule.moving_[band, 1].any()
    without = VectorSeparation(standstill_speed=None).fit(X, tau)
    assert without.labels_[band].mean() >= 0.3


def test_bad_input_is_refused_in_one_line():
    X, tau, label = _run(0, duration=12.0)
    with pytest.raises(ValueError, match="joint_features"):
        VectorSeparation().fit(X[:, :6], tau)
    bad = tau.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        VectorSeparation().fit(X, bad)
    with pytest.raises(ValueError, match="pi must lie"):
        VectorSeparation(pi=1.0).fit(X, tau)
    with pytest.raises(ValueError, match="max_iter must be"):
        VectorSeparation(max_iter=0).fit(X, tau)
    with pytest.raises(ValueError, match="disturbance must be"):
        VectorSeparation(disturbance="walk").fit(X, tau)
    with pytest.raises(ValueError, match="ground-truth label"):
        VectorOracle().fit(X, tau)
    with pytest.raises(ValueError, match="one shape"):
        joint_features(np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((5, 1)))


def test_the_vector_walk_filter_is_the_1dof_filter_on_one_joint():
    """n = 1: vector_ar_loglik equals the 1-DOF switching Kalman filter
    (engine.ar_disturbance_loglik, a separate scalar implementation) to 1e-10."""
    from learning.sem.engine import ar_disturbance_loglik
    from learning.sem.vector_ar import vector_ar_loglik
    rng = np.random.default_rng(4)
    r = np.concatenate([rng.normal(0, 0.02, 30), 0.3 * np.sin(np.linspace(0, np.pi, 25)), rng.normal(0, 0.02, 30)])
    v = rng.uniform(2e-4, 6e-4, r.size)
    want = ar_disturbance_loglik(r, v, 0.09, 0.9, [0.03 ** 2, 0.3 ** 2], 0.95, [0.7, 0.3])
    got = vector_ar_loglik(r[:, None], v[:, None], [[0.09]], 0.9, [[[0.03 ** 2]], [[0.3 ** 2]]], 0.95, [0.7, 0.3])
    assert got == pytest.approx(want, abs=1e-10)


def test_the_walk_filter_takes_no_evidence_where_no_joint_moves():
    from learning.sem.vector_ar import vector_ar_loglik
    rng = np.random.default_rng(5)
    R, V = rng.normal(0, 0.1, (20, 2)), rng.uniform(1e-3, 4e-3, (20, 2))
    V[7:9] = np.inf
    got = vector_ar_loglik(R, V, 0.04 * np.eye(2), 0.9, 0.01 * 0.04 * np.eye(2), 0.95)
    assert np.all(got[7:9] == 0.0) and np.all(np.isfinite(got)) and np.all(got[:7] != 0.0)


def test_the_walk_catches_the_slow_edges_the_white_model_misses():
    """Planted pushes rising and falling as sin^0.5 (slow edges) on seed 1: the white model
    catches 0.91; extended by the time-correlated disturbance ("ar-edges") it catches at
    least 2 points more, keeping every unperturbed sample (the planted run has no misfit)."""
    X, tau, label = _run(1)
    white = _rates(VectorSeparation().fit(X, tau), label)
    walk = _rates(VectorSeparation(disturbance="ar-edges").fit(X, tau), label)
    assert walk[1] >= white[1] + 0.02 and walk[0] >= 0.99, (white, walk)


def test_the_walk_leaves_a_run_without_pushes_nominal():
    """The walk alone explains a smooth nominal misfit too (disturbance "ar" flags most of
    this run): "ar-edges" only extends the white model's flags, so nothing opens here."""
    X, tau, label = _run(2, pushes=False)
    assert VectorSeparation(disturbance="ar-edges").fit(X, tau).labels_.mean() <= 0.02
