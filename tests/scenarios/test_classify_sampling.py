"""classify accepts datasets from other rigs at other rates (docs/design.md section 5)."""
import numpy as np
import pytest

from learning import Dataset, DatasetError
from scenarios.protocols.rates import PI_20HZ, sampling


def _ds(t):
    z = np.zeros_like(t)
    return Dataset(t=t, theta=np.sin(t), theta_dot=np.cos(t), theta_ddot=z, tau=z, meta={})


def test_window_and_prior_follow_the_sample_rate():
    at20 = sampling(_ds(np.arange(400) * 0.05))
    at100 = sampling(_ds(np.arange(2000) * 0.01))
    assert at20["window_samples"] == 5 and at20["pi"] == pytest.approx(PI_20HZ)
    assert at100["window_samples"] == 25  # the same 0.25 s
    # the same switching rate per second: pi^(samples per second) is rate-independent
    assert at100["pi"] ** 100 == pytest.approx(at20["pi"] ** 20)


def test_non_uniform_time_is_refused():
    t = np.cumsum(np.r_[0.0, np.full(199, 0.05)])
    t[100:] += 0.03
    with pytest.raises(DatasetError, match="not uniformly sampled"):
        sampling(_ds(t))


def test_too_short_for_the_window_at_a_high_rate():
    with pytest.raises(DatasetError, match="needs at least 204"):
        sampling(_ds(np.arange(150) * 0.01))


def test_classify_a_foreign_dataset_end_to_end(reproduced, tmp_path):
    """Only the required arrays, no meta, no ground truth: models and figures, no confusion."""
    import json

    from learning import load_dataset, load_model, save_dataset
    from scenarios import classify
    from scenarios.report import classify as classify_report

    out, _ = reproduced
    src = load_dataset(out / "identify" / "dataset.npz")
    foreign = tmp_path / "other_rig.npz"
    save_dataset(foreign, Dataset(t=src.t + 100.0, theta=src.theta, theta_dot=src.theta_dot,
                                  theta_ddot=src.theta_ddot, tau=src.tau, meta={}))
    result = classify.run_classify(classify.ClassifyConfig(dataset=foreign))
    assert result.identify is None and result.heldout is None and result.head.confusion is None
    (tmp_path / "o").mkdir()
    summary = classify_report.present(result, tmp_path / "o")
    assert summary["confusion"] is None and summary["heldout_torque_rmse_Nm"] is None
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["samples"] == len(src.t)
    gp = load_model(tmp_path / "o" / "model_sgn.npz")
    assert gp.n_features_in_ == 4 and np.all(np.isfinite(gp.predict(gp.X_train_[:5])))
    assert (tmp_path / "o" / "fig5_classification.png").is_file()
