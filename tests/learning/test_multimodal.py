"""Stochastic-EM separation (paper Sec. IV-V) on synthetic rig-like two-mode data.

Measured while writing (defaults, augmented features, conftest generator, n = 360,
one period; sampler seed 0): dataset seeds 0-9 kept 0.985 mean / 0.949 min, caught
0.962 mean / 0.794 min. The dataset used here (seed 0) gave kept 265/269, caught
87/87. The assertions leave margin for BLAS rounding differences across machines.
"""

import numpy as np
import pytest

from learning.separation import CLASSIFY_HYPER_MAX_SAMPLES, EXPLICIT_MEAN_OPTIONS
from learning.sem.mean_model import STRIBECK_SPEED, explicit_mean, mean_basis
from learning.sem.multimodal import LABEL_THRESHOLD
from learning import (FEATURE_SETS, Dataset, DisturbanceSEM, SingleGPBaseline, classify, confusion,
                      ffbs_two_state, gibbs_two_state, heldout_rmse, make_features,
                      window_exclusions)


@pytest.fixture(scope="module")
def fits(two_mode_dataset):
    X = make_features(two_mode_dataset, "augmented")
    y = two_mode_dataset.tau
    mk = lambda seed: DisturbanceSEM(feature_names=FEATURE_SETS["augmented"],  # noqa: E731
                                     random_state=seed).fit(X, y)
    return {"a": mk(0), "a_again": mk(0), "b": mk(1)}


def test_recovers_labels(fits, two_mode_dataset):
    c = confusion(fits["a"].labels_, two_mode_dataset.label)
    assert c.unperturbed_total > 200 and c.perturbed_total > 50
    assert c.unperturbed_kept_rate >= 0.90
    assert c.perturbed_caught_rate >= 0.90


def test_labels_are_contiguous_blocks(fits, two_mode_dataset):
    truth = (two_mode_dataset.label != 0).astype(int)
    true_switches = int(np.count_nonzero(np.diff(truth)))
    switches = int(np.count_nonzero(np.diff(fits["a"].labels_)))
    assert switches <= true_switches + 6


def test_seeds_agree(fits):
    agree = np.mean(fits["a"].labels_ == fits["b"].labels_)
    assert agree > 0.95


def test_same_seed_same_result(fits):
    a, b = fits["a"], fits["a_again"]
    np.testing.assert_array_equal(a.labels_, b.labels_)
    np.testing.assert_array_equal(a.membership_, b.membership_)
    assert len(a.trace_) == len(b.trace_)
    for s, t in zip(a.trace_, b.trace_):
        np.testing.assert_array_equal(s.labels, t.labels)
        assert s.log_likelihood == t.log_likelihood and s.sigma_d == t.sigma_d


def test_fitted_state(fits, two_mode_dataset):
    sem = fits["a"]
    n = two_mode_dataset.n_samples
    assert sem.labels_.shape == (n,) and set(np.unique(sem.labels_)) <= {0, 1}
    assert np.all((sem.membership_ >= 0) & (sem.membership_ <= 1))
    np.testing.assert_array_equal(sem.labels_, (sem.membership_ > 0.5).astype(np.int8))
    # the final GP is trained on the nominal samples where the load moves
    moving = np.abs(two_mode_dataset.theta_dot) >= sem.standstill_speed
    np.testing.assert_array_equal(sem.moving_, moving)
    assert sem.gp_.X_train_.shape[0] == int(np.count_nonzero((sem.labels_ == 0) & moving))
    assert sem.sigma_d_bounds_[0] <= sem.sigma_d_ <= sem.sigma_d_bounds_[1]
    assert len(sem.chains_) == 3 and sum(c.selected for c in sem.chains_) == 1
    # the kept chain is the one of highest held-out score under common hyperparameters (learning/sem/chain_choice.py)
    # (a tie, chains with the same split, goes to the highest objective)
    kept = sem.chains_[sem.best_chain_]
    assert kept.selected and sem.best_chain_ == sem.chain_choice_.chosen
    assert kept.choice_score >= max(c.choice_score for c in sem.chains_) - 1e-9
    assert kept.objective == max(c.objective for c in sem.chains_ if c.choice_score >= kept.choice_score - 1e-9)
    assert {it.chain for it in sem.trace_} == {0, 1, 2}
    # true perturbations are 0.1-0.8 N m: sigma_d must be of that order
    assert 0.1 < sem.sigma_d_ < 1.0


def test_separation_beats_single_gp_on_heldout(fits, two_mode_dataset, make_dataset):
    """What separation buys: held-out error on unperturbed samples of fresh data."""
    X = make_features(two_mode_dataset, "augmented")
    single = SingleGPBaseline(feature_names=FEATURE_SETS["augmented"]).fit(X, two_mode_dataset.tau)
    test = make_dataset(seed=101)
    e_sem = heldout_rmse(fits["a"].gp_, test, "augmented")
    e_single = heldout_rmse(single.gp_, test, "augmented")
    assert e_sem < 0.7 * e_single


@pytest.mark.parametrize("sampler", ["ffbs", "gibbs"])
def test_label_samplers_match_exact_marginals(sampler, exact_marginals):
    rng = np.random.default_rng(0)
    ll0 = rng.normal(0, 1.5, 8)
    ll1 = rng.normal(0, 1.5, 8)
    pi = 0.8
    exact = exact_marginals(np.column_stack([ll0, ll1]), pi)[0][:, 1]  # P(perturbed)
    draws = []
    w = np.zeros(8, np.int8)
    for _ in range(6000):
        if sampler == "ffbs":
            w = ffbs_two_state(ll0, ll1, pi, rng)
        else:
            w = gibbs_two_state(w, ll0, ll1, pi, rng)
        draws.append(w)
    emp = np.mean(draws, axis=0)
    np.testing.assert_allclose(emp, exact, atol=0.03)


def test_sticky_prior_gives_blocks():
    rng = np.random.default_rng(1)
    ll0 = rng.normal(0, 1, 300)
    ll1 = rng.normal(0, 1, 300)
    sticky = ffbs_two_state(ll0, ll1, 0.99, rng)
    loose = ffbs_two_state(ll0, ll1, 0.5, rng)
    assert np.count_nonzero(np.diff(sticky)) < np.count_nonzero(np.diff(loose)) / 5


def test_window_exclusions():
    nominal = np.array([1, 1, 0, 1, 1, 0, 1], bool)
    ex = window_exclusions(nominal, 1)
    # nominal subset indices: sample 0->0, 1->1, 3->2, 4->3, 6->4
    assert ex.shape == (7, 3)
    assert ex[0].tolist() == [-1, 0, 1]
    assert ex[2].tolist() == [1, -1, 2]
    assert ex[6].tolist() == [-1, 4, -1]


def test_classify_result(two_mode_dataset):
    res = classify(two_mode_dataset, feature_set="nominal", seed=0, n_iter=6, burn_in=3,
                   inits=("threshold",))
    hp = res.hyperparameters
    assert set(hp) >= {"lengthscale", "sigma_y", "sigma_n", "sigma_d"}
    assert [d["feature"] for d in hp["lengthscale"]] == list(FEATURE_SETS["nominal"])
    for d in hp["lengthscale"]:
        assert d["physical"] > 0 and d["standardised"] > 0
    assert hp["sigma_d"]["physical"] == pytest.approx(res.sem.sigma_d_)
    assert res.confusion.unperturbed_total == int(np.count_nonzero(two_mode_dataset.label == 0))
    assert len(res.trace) == 6
    with pytest.raises(ValueError, match="unknown feature_set"):
        classify(two_mode_dataset, feature_set="foo")
    with pytest.raises(TypeError, match="takes seed="):
        classify(two_mode_dataset, random_state=1)


def test_config_errors(two_mode_dataset):
    X = make_features(two_mode_dataset, "nominal")
    y = two_mode_dataset.tau
    with pytest.raises(ValueError, match="pi must lie"):
        DisturbanceSEM(pi=1.0).fit(X, y)
    with pytest.raises(ValueError, match="burn_in < n_iter"):
        DisturbanceSEM(n_iter=3, burn_in=3).fit(X, y)
    with pytest.raises(ValueError, match="inits"):
        DisturbanceSEM(inits=("magic",)).fit(X, y)
    with pytest.raises(ValueError, match="too few"):
        DisturbanceSEM().fit(X[:30], y[:30])


def _with_standstill(ds, starts, length=6, offset=0.3):
    """``ds`` with the load stuck for ``length`` samples at each of ``starts`` (theta
    held, theta_dot = theta_ddot = 0) while the spring torque winds through a friction
    band of +-``offset`` N m: unperturbed (tau_ext 0, label 0), far off any function
    of the state."""
    th, thd, thdd, tau = ds.theta.copy(), ds.theta_dot.copy(), ds.theta_ddot.copy(), ds.tau.copy()
    ext, lab = ds.tau_ext.copy(), ds.label.copy()
    stuck = np.zeros(ds.n_samples, bool)
    for k, s in enumerate(starts):
        sl = slice(s, s + length)
        th[sl], thd[sl], thdd[sl] = th[s], 0.0, 0.0
        tau[sl] = tau[s] + (-1) ** k * offset * np.linspace(1.0, -1.0, length)
        ext[sl], lab[sl] = 0.0, 0
        stuck[sl] = True
    return Dataset(t=ds.t, theta=th, theta_dot=thd, theta_ddot=thdd, tau=tau, tau_ext=ext, label=lab,
                   meta=ds.meta), stuck


def test_standstill_samples_are_not_flagged(two_mode_dataset):
    # planted: three stuck stretches in unperturbed time; the default standstill rule
    # leaves them to the time prior, without it (standstill_speed=None) they are flagged
    ds = two_mode_dataset
    quiet = [s for s in range(20, ds.n_samples - 20, 3) if np.all(ds.label[s - 8:s + 14] == 0)]
    starts = [quiet[0], quiet[len(quiet) // 2], quiet[-1]]
    assert min(np.diff(starts)) > 20
    planted, stuck = _with_standstill(ds, starts)
    on = classify(planted, "augmented", seed=0)
    off = classify(planted, "augmented", seed=0, standstill_speed=None)
    assert np.count_nonzero(on.labels[stuck]) <= 2
    assert np.count_nonzero(off.labels[stuck]) >= 9
    assert on.confusion.perturbed_caught_rate >= 0.90
    assert not np.any(on.sem.moving_[stuck]) and np.all(off.sem.moving_)


def test_walk_disturbance_recovers_labels(two_mode_dataset):
    res = classify(two_mode_dataset, "augmented", seed=0, disturbance="walk")
    c = res.confusion
    assert c.unperturbed_kept_rate >= 0.90 and c.perturbed_caught_rate >= 0.85


@pytest.mark.parametrize("options, message", [
    (dict(disturbance="pink"), "disturbance must be one of"),
    (dict(standstill_speed=0.0), "standstill_speed must be > 0"),
    (dict(mean="quadratic"), "mean must be one of"),
    (dict(label_threshold=1.0), "label_threshold must lie in"),
])
def test_bad_options_are_refused_naming_the_option(options, message):
    X, y = np.zeros((60, 3)), np.zeros(60)
    with pytest.raises(ValueError, match=message):
        DisturbanceSEM(**options).fit(X, y)


def test_hyperparameter_subset_caps(two_mode_dataset):
    # with the chains' draws as membership and a given threshold the final cap only
    # re-optimises the exported GP: labels are the chains' (same seed), the final
    # hyperparameters are not (posterior="final", the default, labels by that GP's marginals)
    X = make_features(two_mode_dataset, "nominal")
    y = two_mode_dataset.tau
    kw = dict(feature_names=FEATURE_SETS["nominal"], n_iter=8, burn_in=4, random_state=0, posterior="draws",
              label_threshold=0.5)
    a = DisturbanceSEM(**kw).fit(X, y)
    b = DisturbanceSEM(final_max_samples=40, **kw).fit(X, y)
    assert np.array_equal(a.labels_, b.labels_)
    assert a.gp_.X_train_.shape == b.gp_.X_train_.shape
    assert not np.allclose(a.gp_.lengthscale_, b.gp_.lengthscale_, rtol=1e-3)
    for key in ("hyper_max_samples", "final_max_samples"):
        with pytest.raises(ValueError, match=f"{key} must be an integer >= 20"):
            DisturbanceSEM(**{key: 5}).fit(X, y)


# ------------------------------------------------------------ explicit mean
def test_explicit_mean_is_the_least_squares_fit_on_the_training_samples():
    # closed form: y = H beta exactly on the training samples; the others carry a
    # planted offset that must not enter beta (R&W Sec. 2.7, beta at its LS value)
    rng = np.random.default_rng(3)
    th, thd, thdd = rng.uniform(-1.3, 1.3, 80), rng.uniform(-1, 1, 80), rng.uniform(-2, 2, 80)
    H = mean_basis(th, thd, thdd)
    assert H.shape == (80, 8)
    beta = np.array([0.01, 0.72, 0.02, 0.1, 0.008, 0.03, 0.03, 0.01])
    y = H @ beta
    train = np.arange(80) >= 10
    y_off = y.copy()
    y_off[~train] += 0.5
    np.testing.assert_allclose(explicit_mean(H, y_off, train), y, atol=1e-10)
    np.testing.assert_array_equal(explicit_mean(None, y, train), np.zeros(80))


def test_mean_basis_stribeck_columns():
    # e = exp(-(v / STRIBECK_SPEED)^2): at v = STRIBECK_SPEED the Stribeck column is s / e
    v = np.array([STRIBECK_SPEED, -STRIBECK_SPEED, 10.0])
    H = mean_basis(np.full(3, 0.5), v, np.zeros(3))
    np.testing.assert_allclose(H[:, 6], H[:, 3] * np.exp(-1.0) * np.array([1, 1, 0]), atol=1e-12)
    np.testing.assert_allclose(H[:, 7], np.abs(np.sin(0.5)) * H[:, 6])


def _twin_visits(seed: int, amp: float = 0.07):
    """Two sweeps of a rigid-body load with dry, viscous and Stribeck friction (20 Hz,
    330 samples); a small smooth push (peak ``amp`` N m) on the second sweep's upward
    visit of theta 0.3-0.9 rad; returns the dataset and the push's and its same-direction
    twin's slices (the visit of the first sweep, unperturbed)."""
    rng = np.random.default_rng(seed)
    t = np.arange(330) / 20.0
    w = 2 * np.pi / 8.25
    th, thd, thdd = 1.3 * np.sin(w * t), 1.3 * w * np.cos(w * t), -1.3 * w * w * np.sin(w * t)
    s, e = np.tanh(thd / 0.05), np.exp(-(thd / 0.1) ** 2)
    tau = 0.72 * np.sin(th) + (0.1 + 0.03 * np.abs(np.sin(th))) * s * (1 + 0.3 * e) + 0.02 * thd + 0.008 * thdd
    a, n_push = int(round((8.25 + 0.45) * 20)), 14
    ext = np.zeros(330)
    ext[a:a + n_push] = -amp * np.sin(np.linspace(0, np.pi, n_push))
    tau = tau + ext + 0.004 * rng.standard_normal(330)
    lab = np.where(np.abs(ext) > 0.05, 1, np.where(np.abs(ext) < 0.02, 0, -1))
    ds = Dataset(t=t, theta=th, theta_dot=thd, theta_ddot=thdd, tau=tau, tau_ext=ext, label=lab)
    return ds, slice(a, a + n_push), slice(a - 165, a - 165 + n_push)


def test_explicit_mean_flags_the_pushed_visit_not_its_twin():
    # planted: the push must be caught, its unperturbed twin visit must pass
    ds, push, twin = _twin_visits(0)
    res = classify(ds, "augmented", seed=0, **EXPLICIT_MEAN_OPTIONS)
    assert res.sem.mean == "rigid-body" and res.sem.label_threshold == LABEL_THRESHOLD
    assert res.sem.hyper_max_samples == CLASSIFY_HYPER_MAX_SAMPLES
    assert np.count_nonzero(res.labels[push]) >= 10
    assert np.count_nonzero(res.labels[twin]) == 0
    assert res.confusion.unperturbed_kept_rate >= 0.97
    # gp_ predicts tau itself (no explicit mean): trained on tau of the nominal samples
    nom = (res.labels == 0) & res.sem.moving_
    np.testing.assert_allclose(res.gp.y_train_, ds.tau[nom])


def test_label_threshold_sets_the_labels(two_mode_dataset):
    res = classify(two_mode_dataset, "augmented", seed=0, label_threshold=0.9)
    np.testing.assert_array_equal(res.labels, (res.membership > 0.9).astype(np.int8))


def test_the_explicit_mean_needs_its_inputs():
    Xr = np.random.default_rng(0).normal(size=(60, 2))
    with pytest.raises(ValueError, match="needs the inputs"):
        DisturbanceSEM(mean="rigid-body", feature_names=("a", "b")).fit(Xr, Xr[:, 0])
