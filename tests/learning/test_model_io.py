"""Model file: round trip, and clear errors for wrong or corrupt files."""
import json
import os

import numpy as np
import pytest

from learning import (GaussianProcess, ModelError, load_model, save_dataset, save_model)


@pytest.fixture(scope="module")
def fitted(smooth_regression_data):
    X, y = smooth_regression_data
    return GaussianProcess(feature_names=("theta", "theta_dot", "theta_ddot")).fit(X, y)


def test_round_trip(tmp_path, fitted, smooth_regression_data):
    X, _ = smooth_regression_data
    p = tmp_path / "m.npz"
    save_model(p, fitted, extra={"feature_set": "nominal"})
    gp = load_model(p)
    m0, v0 = fitted.predict(X, return_var=True)
    m1, v1 = gp.predict(X, return_var=True)
    np.testing.assert_allclose(m1, m0, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(v1, v0, rtol=1e-10, atol=1e-16)
    assert gp.feature_names_ == fitted.feature_names_
    assert gp.predict_one(X[0]) == pytest.approx(fitted.predict_one(X[0]), rel=1e-12)
    with np.load(p, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
    assert meta["version"] == 1 and meta["extra"] == {"feature_set": "nominal"}
    assert os.listdir(tmp_path) == ["m.npz"]


def test_wrong_file_is_refused(tmp_path, two_mode_dataset):
    p = tmp_path / "dataset.npz"
    save_dataset(p, two_mode_dataset)
    with pytest.raises(ModelError, match="not a .* file"):
        load_model(p)
    q = tmp_path / "junk.npz"
    q.write_bytes(b"garbage")
    with pytest.raises(ModelError, match="not a model .npz"):
        load_model(q)
    with pytest.raises(ModelError, match="does not exist"):
        load_model(tmp_path / "none.npz")


def test_corrupt_and_version(tmp_path, fitted):
    p = tmp_path / "m.npz"
    save_model(p, fitted)
    raw = bytearray(p.read_bytes())
    raw[200:400] = bytes(200)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(ModelError, match="corrupted|inconsistent|not a"):
        load_model(bad)
    with np.load(p, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    meta["version"] = 99
    arrays["meta"] = np.array(json.dumps(meta))
    v = tmp_path / "v99.npz"
    np.savez(v, **arrays)
    with pytest.raises(ModelError, match="version 99"):
        load_model(v)


def test_save_writes_nothing_on_failure(tmp_path, smooth_regression_data):
    with pytest.raises(ModelError, match="fitted"):
        save_model(tmp_path / "m.npz", GaussianProcess())
    assert os.listdir(tmp_path) == []


def _spoilt(tmp_path, fitted, **change):
    p = tmp_path / "m.npz"
    save_model(p, fitted)
    with np.load(p, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update({k: f(arrays[k]) for k, f in change.items()})
    q = tmp_path / "spoilt.npz"
    np.savez(q, **arrays)
    return q


@pytest.mark.parametrize("change, match", [
    (dict(log_params=lambda a: np.full_like(a, 800.0)), r"'log_params' holds 800 at sample 0, past the bound"),
    (dict(log_params=lambda a: a.astype(complex)), r"'log_params' holds complex numbers"),
    (dict(X_train=lambda a: a * 1e300), r"'X_train' holds .* past the bound \|X_train\| <= 1000"),
    (dict(y_train=lambda a: a.astype(str)), r"'y_train' holds text"),
    (dict(x_scale=lambda a: a * 0), r"x_scale, y_scale must be at least 1e-12"),
])
def test_bad_values_are_refused_before_the_gp_without_warnings(tmp_path, fitted, change, match):
    import warnings

    p = _spoilt(tmp_path, fitted, **change)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow in exp (log_params 800) warned twice before
        with pytest.raises(ModelError, match=match):
            load_model(p)


def test_log_params_inside_the_bound_load(tmp_path, fitted):
    """The planted pass: a length scale at e^19.9 (a constant in that input) is a model."""
    from learning.model_io import LOG_PARAMS_BOUND

    def wide(a):
        a = a.copy()
        a[0] = LOG_PARAMS_BOUND - 0.1
        return a

    gp = load_model(_spoilt(tmp_path, fitted, log_params=wide))
    assert gp.hyperparameters_.lengthscale[0] == pytest.approx(np.exp(LOG_PARAMS_BOUND - 0.1))
