"""Every detection method gives a per-sample score on one dataset; the momentum observer
with the learned model ranks samples better than with the analytic one."""
from __future__ import annotations

import numpy as np
import pytest

from learning import auc
from scenarios.sweep.detection import METHODS, detect
from scenarios.identify import IdentifyConfig, run_identify


@pytest.fixture(scope="module")
def ident():
    return run_identify(IdentifyConfig(seed=500))  # a seed the classifier was not tuned on


def test_every_method_scores_every_sample(ident):
    label = ident.dataset.label
    aucs = {}
    for m in METHODS:
        d = detect(ident, m, {})
        assert d.score.shape == d.labels.shape == label.shape and np.all(np.isfinite(d.score))
        assert set(np.unique(d.labels)) <= {0, 1}
        aucs[m] = auc(d.score, label)
    # measured on this seed: sem 0.985, momentum-gp 0.998, momentum-analytic 0.910
    assert aucs["momentum-gp"] > aucs["momentum-analytic"] + 0.05
    assert aucs["sem"] > 0.95 and all(a > 0.6 for a in aucs.values())
    assert aucs["oracle"] >= aucs["sem"] - 0.01  # the model class told the truth is the ceiling


def test_oracle_on_the_ode_plant():
    """The oracle works on the independent plant, and on it beats a residual threshold."""
    ode = run_identify(IdentifyConfig(seed=501, plant="ode", push_amplitude=(0.06, 0.3), release_share=0.4,
                                      torque_noise=0.012))
    o, r = detect(ode, "oracle", {}), detect(ode, "residual-threshold", {})
    label = ode.dataset.label
    assert auc(o.score, label) > 0.9 and auc(o.score, label) >= auc(r.score, label)


def test_same_task_same_score(ident):
    a, b = detect(ident, "student-t", {}), detect(ident, "student-t", {})
    assert np.array_equal(a.score, b.score)
    with pytest.raises(ValueError, match="unknown method"):
        detect(ident, "magic", {})


def test_sem_options_reach_the_classifier(ident):
    from learning import classify

    off = detect(ident, "sem", {"standstill_speed": None})
    ref = classify(ident.dataset, "augmented", seed=0, window=5, pi=0.95, standstill_speed=None)
    # the same fit: the sweep derives pi from the sample times (0.9499999999999993 at n = 495, h = 0.05 + 7e-16)
    np.testing.assert_allclose(off.score, ref.membership, rtol=1e-9, atol=1e-12)
    on = detect(ident, "sem", {})
    # seed 500 has standstill samples at the reversals: the default rule changes the fit
    assert np.any(np.abs(ident.dataset.theta_dot) < 0.017) and not np.array_equal(on.score, off.score)
