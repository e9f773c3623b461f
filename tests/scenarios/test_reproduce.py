"""End-to-end: `sea reproduce --quick`, the paper's verdicts, files and recordings."""
import json
import pathlib

import numpy as np
import pytest

from scenarios.report.rrd_format import entity_paths, read_scalars

SCENARIOS = ("identify", "classify", "zero-impedance", "stiffness", "passivity")


def test_the_files_agree_with_each_other_and_with_the_physics(reproduced):
    """What reproduce wrote is read back with the project's own readers and checked against
    what it must be: the dataset at 20 Hz with its ground truth, the summary's confusion
    counted from that truth, the model predicting the nominal samples, figures that are
    images, a report naming only figures that exist, and no temporary leftovers."""
    import re

    from matplotlib.image import imread

    from learning import load_dataset, load_model, make_features

    out, s = reproduced
    ds = load_dataset(out / "identify" / "dataset.npz")
    assert np.allclose(np.diff(ds.t), 0.05, atol=1e-9)  # 20 Hz
    label = ds.label
    c = json.loads((out / "classify" / "summary.json").read_text())["confusion"]
    assert c["unperturbed_total"] == int(np.sum(label == 0)) and c["perturbed_total"] == int(np.sum(label == 1))
    assert 0 <= c["unperturbed_kept"] <= c["unperturbed_total"] and 0 <= c["perturbed_kept"] <= c["perturbed_total"]
    # the nominal model predicts the unperturbed samples' torque far better than their spread
    gp = load_model(out / "classify" / "model.npz")
    X = make_features(ds, "nominal")
    r = ds.tau[label == 0] - gp.predict(X[label == 0])
    assert np.sqrt(np.mean(r ** 2)) < 0.25 * np.std(ds.tau[label == 0])
    report = (out / "REPORT.md").read_text()
    named = set(re.findall(r"\(([\w/.-]+\.png)\)", report))
    assert {"fig5_classification.png", "zero_impedance.png", "stiffness.png", "passivity.png"} <= {
        pathlib.Path(n).name for n in named}
    for n in named:
        img = imread(out / n)
        assert img.ndim == 3 and min(img.shape[:2]) > 100, n
    for name in SCENARIOS:
        assert not list((out / name).glob(".*.tmp")), name


def test_summaries_agree_with_their_own_runs(reproduced):
    """Every feedforward the experiments promise is in each summary, each verdict agrees
    with the checks it names, and the rendered figures lie in their physical ranges."""
    out, _ = reproduced
    z = json.loads((out / "zero-impedance" / "summary.json").read_text())["feedforward"]
    s = json.loads((out / "stiffness" / "summary.json").read_text())["feedforward"]
    p = json.loads((out / "passivity" / "summary.json").read_text())["feedforward"]
    assert set(z) == set(s) == {"none", "analytic", "gp", "gp-sgn", "gp-sgn+tank"}
    assert set(p) == {"none", "analytic", "gp", "gp-sgn", "viscous-overcomp", "coulomb-overcomp",
                      "gp-sgn+tank", "viscous-overcomp+tank", "coulomb-overcomp+tank"}
    # a passive verdict says every check passed; an active one names the checks that failed
    for v in p.values():
        assert (v["decided_by"] == ["every check passed"]) == v["passive"], v["decided_by"]
    slopes = [v["stiffness_slope"] for v in s.values()]
    assert all(2.5 < k < 5.0 for k in slopes), slopes  # around the commanded 3.5 N m/rad
    assert all(0.0 < v["rms_interaction_torque"] < 1.0 for v in z.values())


def test_gp_lowers_zero_impedance_torque(reproduced):
    _, s = reproduced
    z = s["zero-impedance"]["feedforward"]
    assert z["gp"]["rms_interaction_torque"] < 0.5 * z["none"]["rms_interaction_torque"]
    # the sgn feature learns the Coulomb term too: better still
    assert z["gp-sgn"]["rms_interaction_torque"] < z["gp"]["rms_interaction_torque"]


def test_gp_renders_the_stiffness_within_10_percent(reproduced):
    _, s = reproduced
    st = s["stiffness"]["feedforward"]
    assert st["gp"]["stiffness_slope"] == pytest.approx(3.5, rel=0.10)
    assert abs(st["gp"]["stiffness_slope"] - 3.5) < abs(st["none"]["stiffness_slope"] - 3.5)
    assert st["gp"]["rms_line_error"] < st["none"]["rms_line_error"]


def test_passivity_verdicts(reproduced):
    _, s = reproduced
    p = s["passivity"]["feedforward"]
    assert all(q["passive"] for q in p["gp"]["per_sequence"])  # every strike sequence
    for name in ("none", "analytic", "gp", "gp-sgn+tank", "viscous-overcomp+tank", "coulomb-overcomp+tank"):
        assert p[name]["passive"], (name, p[name]["decided_by"])
    for name in ("gp-sgn", "viscous-overcomp", "coulomb-overcomp"):
        assert not p[name]["passive"], name
        assert p[name]["decided_by"] != ["every check passed"]
    # gp-sgn keeps oscillating after a release: the ring-down decides, not the strikes' t = 0 margin
    # (with the three-pass model 6 of its 7 ring-downs keep oscillating, at two passes all 7)
    assert any("ring-down" in d for d in p["gp-sgn"]["decided_by"])
    rings = p["gp-sgn"]["ring_down"]
    assert sum(not r["decayed"] for r in rings) > len(rings) / 2
    assert p["gp-sgn"]["t0_passive"]  # the old verdict called it passive


def test_guard_keeps_the_transparency_of_gp_sgn(reproduced):
    """Issue 7: zero-impedance RMS torque and stiffness line error of gp-sgn+tank <= 0.05 N m."""
    _, s = reproduced
    z, st = s["zero-impedance"]["feedforward"], s["stiffness"]["feedforward"]
    assert z["gp-sgn+tank"]["rms_interaction_torque"] <= 0.05
    assert st["gp-sgn+tank"]["rms_line_error"] <= 0.05
    # ... which the position-only gp does not reach
    assert z["gp"]["rms_interaction_torque"] > 0.1 and st["gp"]["rms_line_error"] > 0.1
    assert z["gp-sgn+tank"]["unguarded"]["rms_interaction_torque"] == z["gp-sgn"]["rms_interaction_torque"]


def test_passivity_recording_equals_computed_arrays(reproduced):
    """Read /power and /energy back with Rerun's reader; recompute the run in-process."""
    from learning import load_model
    from scenarios.protocols import passivity
    from scenarios.protocols.impedance import make_feedforward_for
    from testbed import MalletThrow, Rig

    out, s = reproduced
    rrd = out / "passivity" / "recording.rrd"
    paths = entity_paths(rrd)
    assert {"/power", "/energy", "/theta", "/tau", "/tau_ext"} <= set(paths)
    assert any(p.startswith("/world") for p in paths)
    proto = s["passivity"]["protocol"]
    strikes = tuple(MalletThrow(d["t"], d["speed"], d["side"]) for d in proto["strikes"][0])
    models = {"gp": (load_model(out / "classify" / "model.npz"), None)}
    pr = passivity.simulate_passivity(Rig(), make_feedforward_for("gp", models), proto["duration_s"], strikes=strikes,
                                 seed=0, tol=s["passivity"]["tol_J"])
    traj, pe = pr.traj, pr.energy
    for entity, values in (("/power", pe.power), ("/energy", pe.energy)):
        t_ns, v = read_scalars(rrd, entity)
        assert np.array_equal(t_ns, np.round(traj.t * 1e9).astype(np.int64))
        assert np.array_equal(v, values)
    # the guard's tank and scale are recorded
    assert {"/guard/tank", "/guard/scale"} <= set(paths)
    _, tank = read_scalars(rrd, "/guard/tank")
    assert tank.max() <= passivity.TANK_CAPACITY + 1e-12 and tank.min() > -0.01


@pytest.mark.parametrize("name", ["identify", "classify", "zero-impedance", "stiffness"])
def test_other_recordings_carry_the_contract_series(reproduced, name):
    out, _ = reproduced
    paths = set(entity_paths(out / name / "recording.rrd"))
    assert {"/theta", "/tau", "/tau_ext"} <= paths
    assert any(p.startswith("/world") for p in paths)
    t, theta = read_scalars(out / name / "recording.rrd", "/theta")
    assert len(t) == len(theta) > 10 and np.all(np.diff(t) > 0)


def test_the_kept_printout_is_what_the_code_prints_now(reproduced):
    """docs/reproduce/REPORT.md, the printout the README quotes, against this run's REPORT.md:
    the claims C2-C7 in the same words, each decimal within 5 % (tests/test_readme.py)."""
    from tests.test_readme import REPORT, drift

    out, _ = reproduced
    assert drift((out / "REPORT.md").read_text(), REPORT.read_text()) == []
