"""Dataset file contract (docs/design.md section 5): round trip and clear errors."""
import json
import os

import numpy as np
import pytest

from learning import (MIN_SAMPLES, Dataset, DatasetError, augmented_features,
                      load_dataset, make_features, nominal_features, save_dataset)


def _arrays(n=48):
    t = np.arange(n) / 20.0
    return {"t": t, "theta": np.sin(t), "theta_dot": np.cos(t), "theta_ddot": -np.sin(t),
            "tau": 0.7 * np.sin(t)}


def _write(path, **arrays):
    np.savez(path, **arrays)
    return path


def test_round_trip(tmp_path, two_mode_dataset):
    p = tmp_path / "d.npz"
    save_dataset(p, two_mode_dataset)
    ds = load_dataset(p)
    for name in ("t", "theta", "theta_dot", "theta_ddot", "tau", "tau_ext", "label"):
        np.testing.assert_array_equal(getattr(ds, name), getattr(two_mode_dataset, name))
    assert ds.meta == two_mode_dataset.meta
    assert ds.label.dtype == np.int64
    assert [f for f in os.listdir(tmp_path)] == ["d.npz"]


def test_foreign_dataset_without_optional_arrays(tmp_path):
    p = _write(tmp_path / "other_rig.npz", **_arrays(), meta=np.array("{}"))
    ds = load_dataset(p)
    assert ds.tau_ext is None and ds.label is None and ds.meta == {}
    # meta may be absent altogether
    ds2 = load_dataset(_write(tmp_path / "nometa.npz", **_arrays()))
    assert ds2.n_samples == 48


def test_float_labels_accepted(tmp_path):
    a = _arrays()
    p = _write(tmp_path / "f.npz", **a, label=np.tile([0.0, 1.0, -1.0, 0.0], 12))
    assert load_dataset(p).label.tolist()[:4] == [0, 1, -1, 0]


def test_features():
    ds = Dataset(**_arrays())
    Xn = nominal_features(ds)
    Xa = augmented_features(ds)
    assert Xn.shape == (48, 3) and Xa.shape == (48, 4)
    np.testing.assert_array_equal(Xa[:, 3], np.sign(ds.theta_dot))
    np.testing.assert_array_equal(make_features(ds, "nominal"), Xn)
    with pytest.raises(ValueError, match="unknown feature_set"):
        make_features(ds, "sign")


@pytest.mark.parametrize("bad,match", [
    ("nan", r"'tau' has 2 non-finite"),
    ("inf", r"'theta' has 1 non-finite"),
    ("unequal", r"'theta_dot' has 47"),
    ("short", rf"at least {MIN_SAMPLES}"),
    ("missing", r"lacks required array\(s\) \['theta_ddot'\]"),
    ("2d", r"'theta' must be 1-D"),
    ("label", r"outside \{-1, 0, 1\}"),
    ("meta", r"not valid JSON"),
    ("time", r"strictly increasing"),
])
def test_bad_arrays(tmp_path, bad, match):
    a = _arrays()
    extra = {}
    if bad == "nan":
        a["tau"][[3, 7]] = np.nan
    elif bad == "inf":
        a["theta"][5] = np.inf
    elif bad == "unequal":
        a["theta_dot"] = a["theta_dot"][:-1]
    elif bad == "short":
        a = _arrays(MIN_SAMPLES - 1)
    elif bad == "missing":
        del a["theta_ddot"]
    elif bad == "2d":
        a["theta"] = np.stack([a["theta"], a["theta"]], axis=1)
    elif bad == "label":
        extra["label"] = np.full(48, 2.0)
    elif bad == "meta":
        extra["meta"] = np.array("{not json")
    elif bad == "time":
        a["t"][10] = a["t"][9]
    p = _write(tmp_path / "bad.npz", **a, **extra)
    with pytest.raises(DatasetError, match=match):
        load_dataset(p)


def test_missing_file(tmp_path):
    with pytest.raises(DatasetError, match="does not exist"):
        load_dataset(tmp_path / "nope.npz")


def test_not_an_npz(tmp_path):
    p = tmp_path / "x.npz"
    p.write_bytes(b"this is not a zip file at all")
    with pytest.raises(DatasetError, match="not an .npz"):
        load_dataset(p)


def test_corrupted_npz(tmp_path):
    p = _write(tmp_path / "c.npz", **_arrays())
    raw = bytearray(p.read_bytes())
    mid = len(raw) // 3
    raw[mid:mid + 200] = bytes(200)  # damage a member, keep the central directory
    p.write_bytes(bytes(raw))
    with pytest.raises(DatasetError, match="corrupted|could not be read"):
        load_dataset(p)


def test_pickled_object_array(tmp_path):
    a = _arrays()
    a["tau"] = np.array([object()] * 48, dtype=object)
    p = tmp_path / "pickled.npz"
    np.savez(p, **a)
    with pytest.raises(DatasetError, match="pickled object arrays"):
        load_dataset(p)


def test_dataset_constructor_validates():
    a = _arrays()
    a["tau"] = a["tau"][:30]
    with pytest.raises(DatasetError, match="equal length"):
        Dataset(**a)
    with pytest.raises(DatasetError, match="JSON"):
        Dataset(**_arrays(), meta={"x": object()})


def test_save_writes_nothing_on_failure(tmp_path):
    with pytest.raises(DatasetError, match="does not exist"):
        save_dataset(tmp_path / "missing_dir" / "d.npz", Dataset(**_arrays()))
    with pytest.raises(DatasetError, match="needs a learning.Dataset"):
        save_dataset(tmp_path / "d.npz", _arrays())
    assert os.listdir(tmp_path) == []


def test_save_is_atomic_replace(tmp_path):
    p = tmp_path / "d.npz"
    save_dataset(p, Dataset(**_arrays(), meta={"v": 1}))
    save_dataset(p, Dataset(**_arrays(50), meta={"v": 2}))
    ds = load_dataset(p)
    assert ds.n_samples == 50 and ds.meta == {"v": 2}
    with np.load(p, allow_pickle=False) as z:
        assert json.loads(str(z["meta"])) == {"v": 2}
    assert os.listdir(tmp_path) == ["d.npz"]


@pytest.mark.parametrize("name", ["t", "theta", "theta_dot", "theta_ddot", "tau", "tau_ext"])
def test_physical_bounds_pass_at_the_bound_and_refuse_past_it(name):
    """docs/design.md section 5: |x| <= BOUNDS[name]; the planted pass is the bound itself."""
    from learning.dataset import BOUNDS

    a = _arrays()
    a["tau_ext"] = np.zeros(48)
    a[name] = a[name].copy()
    a[name][7] = BOUNDS[name] if name != "t" else a[name][7]
    if name == "t":
        a["t"] = a["t"] + BOUNDS["t"] - a["t"][-1]  # the last stamp at the bound, still increasing
    Dataset(**a)
    a[name][7 if name != "t" else -1] = np.nextafter(BOUNDS[name], np.inf)
    with pytest.raises(DatasetError, match=rf"'{name}' holds .* at sample (7|47), past the bound \|{name}\| <= "):
        Dataset(**a)


@pytest.mark.parametrize("dtype, accepted", [("float32", True), ("int64", True), ("uint16", True),
                                             ("complex128", False), ("U8", False), ("bool", False)])
def test_only_real_numbers_are_arrays(dtype, accepted):
    a = _arrays()
    a["theta"] = (np.arange(48) % 5).astype(dtype)
    if accepted:
        assert Dataset(**a).theta.dtype == np.float64
    else:
        with pytest.raises(DatasetError, match="'theta' holds .* not real floats"):
            Dataset(**a)


def test_a_boolean_label_is_a_label():
    a = _arrays()
    assert Dataset(**a, label=np.arange(48) % 2 == 0).label.tolist()[:2] == [1, 0]
