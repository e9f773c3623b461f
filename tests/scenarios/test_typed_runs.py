"""Every scenario as a typed run: ``run_NAME(NAMEConfig) -> result`` with no files written,
configs that refuse bad input when built, and no import circle between modules."""
from pathlib import Path

import numpy as np
import pytest

from scenarios.classify import ClassifyConfig, run_classify
from scenarios.cli.common import UsageError
from scenarios.identify import IdentifyConfig, run_identify
from scenarios.passivity import PassivityConfig, run_passivity
from scenarios.stiffness import StiffnessConfig, run_stiffness
from scenarios.zero_impedance import ZeroImpedanceConfig, run_zero_impedance

ROOT = Path(__file__).resolve().parents[2]


def test_run_identify(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written, here or anywhere relative
    r = run_identify(IdentifyConfig(seed=3, duration=8.0, passes=1))
    assert len(r.samples.t) == 160 and r.dataset.n_samples == 160
    assert r.traj.theta.max() > 1.2 and r.traj.theta.min() < -1.2
    assert 0 < np.mean(r.samples.label == 1) < 0.5 and r.hand is not None
    assert r.dataset.meta["seed"] == 3 and r.plant["mgr_Nm"] == pytest.approx(0.716, abs=1e-3)
    assert list(tmp_path.iterdir()) == []


def test_run_classify_on_a_file(reproduced, tmp_path, monkeypatch):
    out, _ = reproduced
    monkeypatch.chdir(tmp_path)
    r = run_classify(ClassifyConfig(dataset=out / "identify" / "dataset.npz"))
    c = r.head.confusion
    assert c.unperturbed_kept_rate > 0.9 and c.perturbed_caught_rate > 0.9
    assert r.heldout["rmse_augmented_state"] < r.heldout["rmse_nominal_state"]  # claim C3
    assert set(r.fits) == {"nominal", "augmented"} and r.identify is None
    assert list(tmp_path.iterdir()) == []


def test_run_zero_impedance_and_stiffness_without_learned_models(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    z = run_zero_impedance(ZeroImpedanceConfig(feedforward="none,analytic", quick=True))
    assert z.runs["none"].metrics["rms_interaction_torque"] > 0.3
    assert z.runs["analytic"].metrics["rms_interaction_torque"] < 0.2
    assert z.classify is None and z.variants == {}
    s = run_stiffness(StiffnessConfig(feedforward="none,analytic", quick=True))
    assert s.runs["analytic"].metrics["stiffness_slope"] == pytest.approx(3.5, rel=0.05)
    assert s.runs["none"].metrics["stiffness_slope"] > 4.0
    assert list(tmp_path.iterdir()) == []


def test_run_passivity(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_passivity(PassivityConfig(feedforward="none,viscous-overcomp", guard="none", strikes=3, sequences=1))
    assert r.metrics["none"]["passive"] and not r.metrics["viscous-overcomp"]["passive"]
    assert set(r.metrics) == {"none", "viscous-overcomp"} and r.c7 is None
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("make, message", [
    (lambda: IdentifyConfig(duration=-1.0), "--duration"),
    (lambda: IdentifyConfig(seed=-5), "--seed"),
    (lambda: ClassifyConfig(features="magic"), "--features"),
    (lambda: ClassifyConfig(seed=-5), "--seed"),
    (lambda: StiffnessConfig(seed=-5), "--seed"),
    (lambda: ZeroImpedanceConfig(speed=5.0), "--speed"),
    (lambda: ZeroImpedanceConfig(feedforward="viscous-overcomp"), "unknown feedforward"),
    (lambda: StiffnessConfig(K_imp=31.0), "series spring stiffness"),
    (lambda: StiffnessConfig(theta_0=1.2), "range of motion"),
    (lambda: PassivityConfig(overcomp=-1.0), "--overcomp"),
    (lambda: PassivityConfig(feedforward="gp", guard="tank"), "position-only"),
    (lambda: PassivityConfig(gp_model=Path("/nonexistent.npz"), feedforward="gp"), "no model file"),
])
def test_configs_refuse_bad_input_when_built(make, message):
    from controllers import ControllerError

    with pytest.raises((UsageError, ControllerError), match=message):
        make()


def test_size_limits_refuse_before_running(tmp_path):
    """--duration 1e9 and an 8000-sample dataset are refused with the estimate and the flag
    that allows them (issue 11; the limits are scenarios.cli.estimate's, docs/cli.md)."""
    from learning import Dataset, save_dataset
    from scenarios.classify import ClassifyConfig

    with pytest.raises(UsageError, match="--duration 1e.09 s: estimated about 20000000000 samples.*--allow-large"):
        IdentifyConfig(duration=1e9)
    n = 8000
    t = np.arange(n) * 0.05
    big = Dataset(t=t, theta=np.sin(t), theta_dot=np.cos(t), theta_ddot=-np.sin(t), tau=np.sin(t), meta={})
    save_dataset(tmp_path / "big.npz", big)
    with pytest.raises(UsageError, match="8000 samples.*--allow-large"):
        ClassifyConfig(dataset=tmp_path / "big.npz")
    assert ClassifyConfig(dataset=tmp_path / "big.npz", allow_large=True).allow_large  # the flag lets it through


def test_a_dataset_with_constant_theta_is_refused():
    from learning import Dataset, DatasetError

    t = np.arange(200) * 0.05
    with pytest.raises(DatasetError, match="spans only"):
        Dataset(t=t, theta=np.full(200, 0.3), theta_dot=np.zeros(200), theta_ddot=np.zeros(200),
                tau=np.zeros(200), meta={})
