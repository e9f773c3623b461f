"""The plant families and boxes of scenarios/families.py, and the example spec that runs them."""
from pathlib import Path

import numpy as np
import pytest

from scenarios.families import (EVALUATION_BOX, EVALUATION_FAMILIES, EVALUATION_SEEDS, FAMILIES, TUNING_BOX,
                                TUNING_FAMILIES, TUNING_SEEDS, family_knobs, outside_tuning_box)
from scenarios.identify import IdentifyConfig
from scenarios.sweeps import _identify_config, expand, load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]


def test_boxes_and_seeds_are_apart():
    assert not set(TUNING_SEEDS) & set(EVALUATION_SEEDS)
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
    names = {t.params["family"] for t in tasks}
    assert names == set(EVALUATION_FAMILIES)
    t = next(t for t in tasks if t.params["family"] == "ode-heavy")
    cfg = _identify_config(t.params, t.seed)
    assert (cfg.plant, cfg.mgr_scale, cfg.push_amplitude, cfg.torque_noise) == ("ode", 1.4, (0.06, 0.3), 0.012)


def test_classify_records_its_choice_in_the_summary(tmp_path):
    """An ODE plant's dataset through sea run classify --select standstill: summary.json says
    which standstill rule was kept and every candidate's criterion; without --select, the defaults."""
    import json

    from learning import save_dataset
    from scenarios import classify
    from scenarios.identify import run_identify

    ds = run_identify(IdentifyConfig(seed=7, plant="ode", duration=12.0)).dataset
    save_dataset(tmp_path / "ode.npz", ds)
    result = classify.run_classify(classify.ClassifyConfig(dataset=tmp_path / "ode.npz", select="standstill"))
    (tmp_path / "o").mkdir()
    classify.present(result, tmp_path / "o")
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    sel = summary["selection"]
    # the kept chain and the criterion it was kept by (learning/chain_choice.py)
    cc = summary["sampler"]["chain_choice"]
    assert "held-out" in cc["criterion"] and cc["scores_nats"][cc["chosen"]] == max(cc["scores_nats"])
    assert [c["selected"] for c in summary["sampler"]["chains"]].index(True) == cc["chosen"]
    vals = [c["heldout_loglik"] for c in sel["candidates"]]
    assert sel["chosen"] == sel["candidates"][int(np.argmax(vals))]["options"] and "held-out" in sel["criterion"]
    assert result.head.sem.standstill_speed == sel["chosen"]["standstill_speed"]
    with pytest.raises(Exception, match="--select"):
        classify.ClassifyConfig(select="sometimes")
