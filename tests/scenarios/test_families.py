"""The plant families and boxes of scenarios/protocols/families.py, and the example spec that runs them."""
from pathlib import Path

import numpy as np
import pytest

from scenarios.protocols.families import (EVALUATION_BOX, EVALUATION_FAMILIES, EVALUATION_SEEDS, EVALUATION_SEEDS_2,
                                          EVALUATION_SEEDS_3, FAMILIES, TUNING_BOX, TUNING_FAMILIES, family_knobs,
                                          outside_tuning_box)
from scenarios.identify import IdentifyConfig
from scenarios.protocols.tuning import FAMILY_SEEDS
from scenarios.sweep.tasks import _identify_config, expand
from scenarios.sweep.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]


def test_boxes_and_seeds_are_apart():
    assert not set(FAMILY_SEEDS) & set(EVALUATION_SEEDS)
    assert not set(FAMILY_SEEDS) & set(EVALUATION_SEEDS_2) and not set(EVALUATION_SEEDS) & set(EVALUATION_SEEDS_2)
    assert not set(FAMILY_SEEDS) & set(EVALUATION_SEEDS_3)
    assert not (set(EVALUATION_SEEDS) | set(EVALUATION_SEEDS_2)) & set(EVALUATION_SEEDS_3)
    assert all(not outside_tuning_box(k) for k in TUNING_FAMILIES.values())
    for name, knobs in EVALUATION_FAMILIES.items():
        assert knobs["plant"] != "rig" or len(outside_tuning_box(knobs)) >= 2, name
        for k, v in knobs.items():  # inside the evaluation box
            r = EVALUATION_BOX[k]
            assert (v in r) if isinstance(r, list) else r[0] <= v <= r[1], (name, k)
    assert set(TUNING_BOX) <= set(EVALUATION_BOX)
    assert any(k["plant"] == "ode" for k in EVALUATION_FAMILIES.values())
    assert all(k["plant"] == "rig" for k in TUNING_FAMILIES.values())
    with pytest.raises(ValueError, match="unknown plant family"):
        family_knobs("mars")


def test_every_family_is_a_valid_identify_config():
    for name in FAMILIES:
        k = family_knobs(name)
        cfg = IdentifyConfig(seed=1, **dict(k, push_amplitude=tuple(k["push_amplitude"])))
        assert cfg.torque_noise == 0.012 and cfg.release_share == 0.4


def test_the_example_spec_runs_the_evaluation_families_on_the_evaluation_seeds():
    spec = parse_spec(load_spec(ROOT / "examples" / "sweep-families.toml"))
    assert tuple(spec.seeds) == tuple(EVALUATION_SEEDS) and "oracle" in spec.methods and "sem" in spec.methods
    tasks = expand(spec, "v")
    names = {t.params["task.family"] for t in tasks}
    assert names == set(EVALUATION_FAMILIES)
    t = next(t for t in tasks if t.params["task.family"] == "ode-heavy")
    cfg = _identify_config(t.params, t.seed)
    assert (cfg.plant, cfg.mgr_scale, cfg.push_amplitude, cfg.torque_noise) == ("ode", 1.4, (0.06, 0.3), 0.012)


def test_classify_records_its_choice_in_the_summary(tmp_path):
    """An ODE plant's dataset through sea run classify --select standstill: summary.json says
    which standstill rule was kept and every candidate's criterion; without --select, the defaults."""
    import json

    from learning import save_dataset
    from scenarios import classify
    from scenarios.report import classify as classify_report
    from scenarios.identify import run_identify

    ds = run_identify(IdentifyConfig(seed=7, plant="ode", duration=12.0)).dataset
    save_dataset(tmp_path / "ode.npz", ds)
    result = classify.run_classify(classify.ClassifyConfig(dataset=tmp_path / "ode.npz", select="standstill"))
    (tmp_path / "o").mkdir()
    classify_report.present(result, tmp_path / "o")
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    sel = summary["selection"]
    # the kept chain and the criterion it was kept by (learning/sem/chain_choice.py)
    cc = summary["sampler"]["chain_choice"]
    assert "held-out" in cc["criterion"] and cc["scores_nats"][cc["chosen"]] == max(cc["scores_nats"])
    assert [c["selected"] for c in summary["sampler"]["chains"]].index(True) == cc["chosen"]
    vals = [c["heldout_loglik"] for c in sel["candidates"]]
    assert sel["chosen"] == sel["candidates"][int(np.argmax(vals))]["options"] and "held-out" in sel["criterion"]
    assert result.head.sem.standstill_speed == sel["chosen"]["standstill_speed"]
    with pytest.raises(Exception, match="--select"):
        classify.ClassifyConfig(select="sometimes")



def test_no_evaluation_seed_set_meets_a_tuning_seed():
    """Every evaluation set named in code lies outside every set a default was tuned on
    (``scenarios.protocols.tuning``); the checker itself finds a planted overlap."""
    from scenarios.protocols import tuning
    from scenarios.report.reproduce import QUICK_UNSEEN_SEEDS, UNSEEN_SEEDS
    from tests.scenarios.test_learning_on_rig import SEEDS as DATASET_TEST_SEEDS

    def overlaps(evaluations):
        return {k: sorted(set(v) & set(tuning.TUNING_SEEDS)) for k, v in evaluations.items()
                if set(v) & set(tuning.TUNING_SEEDS)}

    evaluations = {"reproduce C1": UNSEEN_SEEDS, "reproduce --quick C1": QUICK_UNSEEN_SEEDS,
                   "families": EVALUATION_SEEDS, "families, second set": EVALUATION_SEEDS_2,
                   "families, third set": EVALUATION_SEEDS_3, "C1 40 seeds": list(range(100, 120)) + list(range(300, 320)),
                   "C1 200 seeds": range(1000, 1200), "modes": range(7700, 7710)}
    assert overlaps(evaluations) == {}
    # the separation test's datasets (no payloads) share numbers with the modes' tuning seeds only
    assert not set(DATASET_TEST_SEEDS) & set(tuning.CLASSIFIER_SEEDS + tuning.HARD_REGIME_SEEDS + tuning.FAMILY_SEEDS)
    assert overlaps({"planted": range(5, 12)}) == {"planted": [5, 6, 7]}
    # the arm's separation (benchmarks/eval_arm_separation.py) against the arm's own tuning seeds
    import importlib.util
    spec = importlib.util.spec_from_file_location("eval_arm_separation", ROOT / "benchmarks" / "eval_arm_separation.py")
    arm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(arm)
    assert not set(arm.EVALUATION_SEEDS) & set(tuning.ARM_SEPARATION_SEEDS)
    assert set(FAMILY_SEEDS) <= set(tuning.TUNING_SEEDS)  # the families' box is one of the sets
    assert tuning.describe(tuning.CLASSIFIER_SEEDS) == "0-7, 20-59"
