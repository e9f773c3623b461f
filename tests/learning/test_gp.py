"""Exact GP: peer-library equality (scikit-learn), closed forms, gradients."""
import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from learning import CholeskyError, GaussianProcess

LS = np.array([0.7, 1.3, 2.0])
SY, SN = 1.4, 0.2


def fixed_gp(X, y, **kw):
    return GaussianProcess(lengthscale=LS, sigma_y=SY, sigma_n=SN, optimizer=None, **kw).fit(X, y)


def sklearn_peer(gp, X, y):
    """sklearn GPR on our standardised inputs with the same fixed hyperparameters;
    normalize_y=True standardises y exactly as we do (mean, population std)."""
    kernel = (ConstantKernel(SY ** 2, "fixed") * RBF(LS, "fixed")
              + WhiteKernel(SN ** 2, "fixed"))
    Xs = (X - gp.x_mean_) / gp.x_scale_
    return GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None,
                                    normalize_y=True).fit(Xs, y)


def test_posterior_equals_sklearn(smooth_regression_data):
    X, y = smooth_regression_data
    gp = fixed_gp(X, y)
    sk = sklearn_peer(gp, X, y)
    rng = np.random.default_rng(1)
    Xq = rng.uniform(-1.5, 1.5, size=(25, 3)) * np.array([1.3, 0.5, 0.2])
    mean, var = gp.predict(Xq, return_var=True, include_noise=True)  # sklearn's variance includes WhiteKernel
    m_sk, s_sk = sk.predict((Xq - gp.x_mean_) / gp.x_scale_, return_std=True)
    np.testing.assert_allclose(mean, m_sk, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(var, s_sk ** 2, rtol=1e-8, atol=1e-14)
    _, var_f = gp.predict(Xq, return_var=True, include_noise=False)
    np.testing.assert_allclose(var - var_f, (SN * gp.y_scale_) ** 2, rtol=1e-10)


def test_log_marginal_likelihood_equals_sklearn(smooth_regression_data):
    X, y = smooth_regression_data
    gp = fixed_gp(X, y)
    sk = sklearn_peer(gp, X, y)
    assert gp.log_marginal_likelihood() == pytest.approx(sk.log_marginal_likelihood_value_, rel=1e-10)
    # and at another theta, with gradient, against sklearn's kernel parameterisation
    kernel = (ConstantKernel(1.0) * RBF(np.ones(3)) + WhiteKernel(0.1))
    sk2 = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None, normalize_y=True).fit(
        (X - gp.x_mean_) / gp.x_scale_, y)
    theta = np.log([0.5, 0.9, 3.0, 0.8, 0.3])
    # sklearn theta: [log c, log l_1..3, log noise] with c = sigma_y^2, noise = sigma_n^2
    sk_theta = np.concatenate([[2 * theta[3]], theta[:3], [2 * theta[4]]])
    v_sk, g_sk = sk2.log_marginal_likelihood(sk_theta, eval_gradient=True)
    v, g = gp.log_marginal_likelihood(theta, eval_gradient=True)
    assert v == pytest.approx(v_sk, rel=1e-10)
    # chain rule: d/dlog sigma = 2 d/dlog sigma^2
    np.testing.assert_allclose(g, np.concatenate([g_sk[1:4], [2 * g_sk[0], 2 * g_sk[4]]]),
                               rtol=1e-7, atol=1e-9)


def test_loo_closed_form_equals_explicit_refits(smooth_regression_data):
    X, y = smooth_regression_data
    gp = fixed_gp(X, y)
    mu, var = gp.loo_mean_var()
    Xs = (X - gp.x_mean_) / gp.x_scale_
    ys = (y - gp.y_mean_) / gp.y_scale_
    for i in range(X.shape[0]):
        keep = np.arange(X.shape[0]) != i
        d2 = (((Xs[keep][:, None, :] - Xs[keep][None, :, :]) / LS) ** 2).sum(-1)
        K = SY ** 2 * np.exp(-0.5 * d2) + SN ** 2 * np.eye(keep.sum())
        k = SY ** 2 * np.exp(-0.5 * (((Xs[keep] - Xs[i]) / LS) ** 2).sum(-1))
        m_i = k @ np.linalg.solve(K, ys[keep])
        v_i = SY ** 2 + SN ** 2 - k @ np.linalg.solve(K, k)
        assert mu[i] == pytest.approx(gp.y_mean_ + gp.y_scale_ * m_i, rel=1e-9, abs=1e-12)
        assert var[i] == pytest.approx(gp.y_scale_ ** 2 * v_i, rel=1e-8)


def test_predict_excluding_equals_explicit_refit(smooth_regression_data):
    X, y = smooth_regression_data
    gp = fixed_gp(X, y)
    rng = np.random.default_rng(3)
    Xq = np.vstack([X[5], rng.normal(size=3) * 0.5, X[17]])
    exclude = np.array([[4, 5, 6, -1], [0, 1, 2, 3], [-1, -1, -1, -1]])
    mean, var = gp.predict_excluding(Xq, exclude, include_noise=True)
    for q in range(3):
        keep = np.setdiff1d(np.arange(X.shape[0]), exclude[q][exclude[q] >= 0])
        ref = GaussianProcess.from_state(X[keep], y[keep], x_mean=gp.x_mean_, x_scale=gp.x_scale_,
                                         y_mean=gp.y_mean_, y_scale=gp.y_scale_,
                                         hyperparameters=gp.hyperparameters_)
        m_ref, v_ref = ref.predict(Xq[q:q + 1], return_var=True, include_noise=True)
        assert mean[q] == pytest.approx(m_ref[0], rel=1e-8, abs=1e-10)
        assert var[q] == pytest.approx(v_ref[0], rel=1e-7)


def _central_diff(f, x, h=1e-6):
    g = np.zeros_like(x)
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        g[j] = (f(x + e) - f(x - e)) / (2 * h)
    return g


@pytest.mark.parametrize("which", ["log_marginal_likelihood", "loo_log_likelihood"])
def test_gradients_match_finite_differences(smooth_regression_data, which):
    X, y = smooth_regression_data
    gp = fixed_gp(X, y)
    f = getattr(gp, which)
    for theta in (np.log([0.5, 0.9, 3.0, 0.8, 0.3]), np.log([2.0, 0.3, 1.0, 1.5, 0.05])):
        _, g = f(theta, eval_gradient=True)
        g_fd = _central_diff(lambda p: f(p), theta)
        np.testing.assert_allclose(g, g_fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("objective", ["marginal", "loo"])
def test_fit_raises_objective(smooth_regression_data, objective):
    X, y = smooth_regression_data
    init = dict(lengthscale=3.0, sigma_y=0.5, sigma_n=0.5)
    fixed = GaussianProcess(optimizer=None, objective=objective, **init).fit(X, y)
    fitted = GaussianProcess(objective=objective, **init).fit(X, y)
    f = "log_marginal_likelihood" if objective == "marginal" else "loo_log_likelihood"
    before, after = getattr(fixed, f)(), getattr(fitted, f)()
    assert after > before + 1.0
    lo, hi = fitted.log_bounds_[:, 0], fitted.log_bounds_[:, 1]
    assert np.all(fitted.log_params_ >= lo - 1e-12) and np.all(fitted.log_params_ <= hi + 1e-12)


def test_default_bounds_by_feature_name(smooth_regression_data):
    X, y = smooth_regression_data
    gp = GaussianProcess(feature_names=("theta", "theta_dot", "theta_ddot")).fit(X, y)
    np.testing.assert_allclose(np.exp(gp.log_bounds_[:3, 0]), [0.3, 0.5, 0.5])
    assert np.all(gp.lengthscale_ >= np.array([0.3, 0.5, 0.5]) * (1 - 1e-9))


def test_hyperparameters_physical_units(smooth_regression_data):
    X, y = smooth_regression_data
    gp = fixed_gp(X, y, feature_names=("theta", "theta_dot", "theta_ddot"))
    hp = gp.hyperparameters()
    ls = hp["lengthscale"]
    assert [d["feature"] for d in ls] == ["theta", "theta_dot", "theta_ddot"]
    np.testing.assert_allclose([d["physical"] for d in ls], LS * X.std(axis=0), rtol=1e-12)
    np.testing.assert_allclose([d["paper_convention_physical"] for d in ls],
                               np.sqrt(2) * LS * X.std(axis=0), rtol=1e-12)
    assert hp["sigma_n"]["physical"] == pytest.approx(SN * y.std())
    assert hp["sigma_y"]["standardised"] == pytest.approx(SY)


def test_predict_one_equals_predict(smooth_regression_data):
    X, y = smooth_regression_data
    gp = GaussianProcess().fit(X, y)
    rng = np.random.default_rng(7)
    Xq = np.vstack([X[:5], rng.uniform(-2, 2, size=(20, 3))])
    ref = gp.predict(Xq)
    got = np.array([gp.predict_one(x) for x in Xq])
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("d", [3, 4])
def test_position_expansion_reproduces_mean(d):
    rng = np.random.default_rng(d)
    n = 60
    theta = rng.uniform(-1.3, 1.3, n)
    theta_dot = rng.normal(0.2, 0.4, n)
    cols = [theta, theta_dot, rng.normal(0.05, 0.2, n)] + ([np.sign(theta_dot)] if d == 4 else [])
    X = np.column_stack(cols)
    y = 0.7 * np.sin(theta) + 0.1 * np.sign(theta_dot) + 0.01 * rng.standard_normal(n)
    gp = GaussianProcess(lengthscale=[0.8, 1.1, 2.0, 1.5][:d], sigma_y=1.2, sigma_n=0.05,
                         optimizer=None).fit(X, y)
    exp = gp.position_expansion()
    th = np.linspace(-1.6, 1.6, 41)
    Xq = np.column_stack([th] + [np.zeros_like(th)] * (d - 1))
    direct = exp.offset + np.exp(
        -(th[:, None] - exp.centers) ** 2 / (2 * exp.lengthscale ** 2)) @ exp.weights
    np.testing.assert_allclose(direct, gp.predict(Xq), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(exp(th), direct, rtol=1e-12)
    assert exp.centers.shape == (n,) and exp.weights.shape == (n,)
    assert exp.lengthscale == pytest.approx(0.8 * theta.std())


def test_cholesky_failure_has_clear_error():
    X = np.repeat(np.array([[0.1, 0.2], [0.5, -0.3], [0.9, 0.0]]), 20, axis=0)
    y = np.repeat([1.0, 2.0, 0.5], 20)
    with pytest.raises(CholeskyError, match="duplicate"):
        GaussianProcess(lengthscale=1.0, sigma_y=1.0, sigma_n=1e-12, optimizer=None,
                        jitter=False).fit(X, y)
    gp = GaussianProcess(lengthscale=1.0, sigma_y=1.0, sigma_n=1e-12, optimizer=None,
                         jitter=True).fit(X, y)
    assert gp.jitter_ > 0


def test_input_errors(smooth_regression_data):
    X, y = smooth_regression_data
    with pytest.raises(ValueError, match="finite"):
        GaussianProcess().fit(np.where(X > 0.9, np.nan, X), y)
    with pytest.raises(ValueError, match="one value per row"):
        GaussianProcess().fit(X, y[:-1])
    with pytest.raises(ValueError, match="not fitted"):
        GaussianProcess().predict(X)
    with pytest.raises(ValueError, match="low <= high"):
        GaussianProcess(sigma_n_bounds=(1.0, 0.1)).fit(X, y)
    gp = fixed_gp(X, y)
    with pytest.raises(ValueError, match="shape"):
        gp.predict(np.zeros((2, 4)))


def test_hyperparameters_value_object(smooth_regression_data):
    import dataclasses

    from learning import Hyperparameters
    X, y = smooth_regression_data
    gp = GaussianProcess(feature_names=("theta", "theta_dot", "w")).fit(X, y)
    hp = gp.hyperparameters_
    # the log vector round-trips bit for bit, and the values are those the GP uses
    assert np.array_equal(hp.to_log_params(), gp.log_params_)
    assert np.array_equal(hp.lengthscale, gp.lengthscale_) and hp.sigma_n == gp.sigma_n_
    assert hp.units == ("rad", "rad/s", "feature unit")
    with pytest.raises(dataclasses.FrozenInstanceError):
        hp.sigma_y = 1.0
    with pytest.raises(ValueError):
        hp.lengthscale[0] = 1.0
    assert Hyperparameters.from_log_params(gp.log_params_, hp.feature_names) == hp
    r = hp.rescaled(np.array([2.0, 1.0, 0.5]), 4.0)
    np.testing.assert_allclose(r.lengthscale, hp.lengthscale * [2.0, 1.0, 0.5], rtol=1e-14)
    assert r.sigma_y == pytest.approx(4.0 * hp.sigma_y, rel=1e-14)
    with pytest.raises(ValueError, match="positive and finite"):
        Hyperparameters(lengthscale=[1.0, -1.0], sigma_y=1.0, sigma_n=0.1, feature_names=("a", "b"))


def test_from_state_reproduces_the_fitted_gp(smooth_regression_data):
    X, y = smooth_regression_data
    gp = GaussianProcess(objective="loo").fit(X, y)
    back = GaussianProcess.from_state(gp.X_train_, gp.y_train_, x_mean=gp.x_mean_,
                                      x_scale=gp.x_scale_, y_mean=gp.y_mean_,
                                      y_scale=gp.y_scale_, hyperparameters=gp.hyperparameters_,
                                      objective=gp.objective)
    np.testing.assert_array_equal(back.alpha_, gp.alpha_)
    np.testing.assert_array_equal(back.log_params_, gp.log_params_)
    with pytest.raises(ValueError, match="one per column"):
        GaussianProcess.from_state(X[:, :2], y, x_mean=gp.x_mean_, x_scale=gp.x_scale_,
                                   y_mean=gp.y_mean_, y_scale=gp.y_scale_,
                                   hyperparameters=gp.hyperparameters_)
