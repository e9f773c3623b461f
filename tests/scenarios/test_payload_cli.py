"""sea run identify --payloads and sea run modes (classify --modes): outputs and one-line refusals."""
import json
import subprocess
import sys

import numpy as np
import pytest

from learning import ModelError, load_mode_index


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True)


def _nothing_written(out):
    return not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("masses, fragment", [
    ("0,-0.3", ">= 0"), ("0,nan", "finite"), ("0.3,0.3", "repeat"), ("0,0.1,0.2,0.3,0.4", "holds 3"),
    ("a,b", "comma-separated"),
])
def test_identify_refuses_bad_payloads_in_one_line(tmp_path, masses, fragment):
    out = tmp_path / "o"
    r = _sea("run", "identify", "--payloads", masses, "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2 and fragment in r.stderr, r.stderr
    errors = [line for line in r.stderr.splitlines() if "error:" in line]  # argparse: usage, then one error line
    assert len(errors) == 1 and fragment in errors[0] and "Traceback" not in r.stderr
    assert _nothing_written(out)


@pytest.mark.parametrize("args, fragment", [
    (("--modes", "0"), "1..8"), (("--modes", "9"), "1..8"), (("--modes", "two"), "neither"),
    (("--perturbed",), "--perturbed adds"),
])
def test_classify_refuses_bad_mode_options(tmp_path, args, fragment):
    out = tmp_path / "o"
    r = _sea("run", "classify", *args, "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2 and fragment in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and _nothing_written(out)


def test_identify_with_payloads_writes_the_mode_array(tmp_path):
    out = tmp_path / "id"
    r = _sea("run", "identify", "--payloads", "0,0.3,0.6", "--duration", "20", "--switches", "2",
             "--no-perturbation", "--seed", "5", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    with np.load(out / "dataset.npz", allow_pickle=False) as z:
        mode, t = z["mode"], z["t"]
        meta = json.loads(str(z["meta"]))
    assert meta["payload_masses_kg"] == [0.0, 0.3, 0.6] and len(meta["payload_switch_times_s"]) == 2
    # -1 exactly around each change: within the 0.101 s filter window of a switch time
    for ts in meta["payload_switch_times_s"]:
        assert np.any(mode[np.abs(t - ts) < 0.06] == -1)
    assert set(np.unique(mode)) <= {-1, 0, 1, 2} and len(set(mode[mode >= 0].tolist())) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["payloads"]["samples_during_change"] == int(np.sum(mode == -1))


def test_classify_with_modes_is_the_modes_experiment():
    """``sea run classify --modes K`` runs ``sea run modes`` (one typed experiment): the same
    config, and a classify-only option is refused with it."""
    import argparse

    from scenarios import classify
    from scenarios.cli.args import classify as classify_args
    from scenarios.cli.args import modes as modes_args
    from scenarios.cli.common import UsageError

    def parse(module, argv):
        p = argparse.ArgumentParser()
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--model", default=None)
        module.add_arguments(p)
        return p.parse_args(argv)

    argv = ["--modes", "3", "--perturbed", "--seed", "4"]
    assert classify_args.config_from_args(parse(classify_args, argv)) == modes_args.config_from_args(parse(modes_args, argv))
    assert isinstance(classify_args.config_from_args(parse(classify_args, ["--seed", "4"])), classify.ClassifyConfig)
    with pytest.raises(UsageError, match="--select"):
        classify_args.config_from_args(parse(classify_args, argv + ["--select", "auto"]))


def test_modes_writes_models_an_index_and_labels(tmp_path):
    ident = tmp_path / "id"
    r = _sea("run", "identify", "--payloads", "0,0.3,0.6", "--no-perturbation", "--seed", "301",
             "--out", str(ident), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "cl"
    r = _sea("run", "modes", "--modes", "3", "--dataset", str(ident / "dataset.npz"), "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())["modes"]
    assert s["n_modes"] == 3 and s["accuracy"] >= 0.95 and len(s["per_mode"]) == 3
    # no pushes in this run: the evidence keeps the perturbed state out, in one line naming the flag
    said = [line for line in r.stderr.splitlines() if "perturbed state" in line]
    assert len(said) == 1 and "no perturbed state" in said[0] and "pass --perturbed" in said[0], r.stderr
    assert s["choices"]["perturbed"]["chosen_by"] == "evidence" and not s["choices"]["perturbed"]["added"]
    assert s["choices"]["perturbed"]["bic_drop"] < 0 and s["choices"]["n_modes"]["chosen_by"] == "given"
    assert np.array(s["confusion"]).sum() == 1000 - s["samples_left_out"]
    with np.load(out / "labels.npz", allow_pickle=False) as z:
        assert z["mode"].shape == (1000,) and z["p_mode"].shape == (1000, 3)
        assert np.allclose(z["p_mode"].sum(axis=1), 1) and "perturbed" not in z.files
    models = load_mode_index(out / "modes.json")
    assert len(models.gps) == 3 and models.payload_masses == (0.0, 0.3, 0.6)
    (out / "model_mode1.npz").unlink()
    with pytest.raises(ModelError, match="missing model") as info:
        load_mode_index(out / "modes.json")
    assert "\n" not in str(info.value)


def test_payload_switch_refuses_a_mode_index_pointing_at_a_missing_model(tmp_path):
    index = tmp_path / "modes.json"
    index.write_text(json.dumps(dict(format="sea-testbed mode index", version=1, n_modes=3, feature_set="augmented",
                                     models=["a.npz", "b.npz", "c.npz"], gravity_gains_Nm=[0.7, 1.0, 1.3])))
    out = tmp_path / "o"
    r = _sea("run", "payload-switch", "--modes-index", str(index), "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2 and "missing model" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and _nothing_written(out)
