"""The learner on the simulated rig's own data (these tests need the testbed, so they
live with the scenarios): claim C1, both rates beat the paper on unseen seeds, and
payload modes recovered from a rig run.

The learner's defaults were tuned on ``scenarios.protocols.tuning.CLASSIFIER_SEEDS``; these seeds
are not among them (tests/scenarios/test_families.py).  benchmarks/eval_classification.py runs the same check over 20 seeds.
"""
import numpy as np
import pytest

from learning import classify, classify_modes

PAPER_KEPT, PAPER_CAUGHT = 192 / 235, 78 / 92  # 81.7 %, 84.8 %
SEEDS = (200, 201, 202)


@pytest.fixture(scope="module")
def results():
    from scenarios.identify import IdentifyConfig, run_identify

    out = []
    for seed in SEEDS:
        ds = run_identify(IdentifyConfig(seed=seed)).dataset
        out.append(classify(ds, "augmented", seed=0).confusion)
    return out


def test_beats_the_paper_on_every_unseen_dataset(results):
    kept = np.array([c.unperturbed_kept_rate for c in results])
    caught = np.array([c.perturbed_caught_rate for c in results])
    assert np.all(kept > PAPER_KEPT), kept
    assert np.all(caught > PAPER_CAUGHT), caught
    # and by a margin on average (benchmarks/eval_classification.py measures 40 seeds)
    assert kept.mean() > 0.9 and caught.mean() > 0.9


def test_modes_on_rig_data_are_recovered():
    from scenarios.identify import IdentifyConfig, run_identify

    ds = run_identify(IdentifyConfig(seed=300, duration=50.0, passes=6, perturb=False,
                                     payloads=(0.0, 0.3, 0.6))).dataset
    res = classify_modes(ds, 3, seed=0)
    assert res.accuracy >= 0.95 and res.permutation == (0, 1, 2)
    mgr = ds.meta["payload_mgr_Nm"]
    assert np.allclose(res.gravity_gains, mgr, rtol=0.03)
    assert len(res.gps) == 3 and res.confusion.shape == (3, 3)
