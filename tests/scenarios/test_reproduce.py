"""End-to-end: `sea reproduce --quick`, the paper's verdicts, files and recordings."""
import json

import numpy as np
import pytest

from scenarios.recording import entity_paths, read_scalars

SCENARIOS = ("identify", "classify", "zero-impedance", "stiffness", "passivity")


def test_every_scenario_wrote_its_files(reproduced):
    out, _ = reproduced
    assert (out / "REPORT.md").is_file()
    for name in SCENARIOS:
        d = out / name
        assert (d / "summary.json").is_file() and (d / "recording.rrd").is_file(), name
        assert list(d.glob("*.png")), name
        assert not list(d.glob(".*.tmp")), name  # no temporary leftovers
    assert (out / "identify" / "dataset.npz").is_file()
    assert (out / "classify" / "model.npz").is_file() and (out / "classify" / "model_sgn.npz").is_file()
    report = (out / "REPORT.md").read_text()
    for fig in ("fig5_classification.png", "zero_impedance.png", "stiffness.png", "passivity.png"):
        assert fig in report


def test_summary_contract_keys(reproduced):
    out, _ = reproduced
    c = json.loads((out / "classify" / "summary.json").read_text())
    assert set(c["confusion"]) >= {"unperturbed_kept", "unperturbed_total", "perturbed_kept", "perturbed_total"}
    assert all(isinstance(c["confusion"][k], int) for k in ("unperturbed_kept", "perturbed_total"))
    assert set(c["hyperparameters"]) >= {"lengthscale", "sigma_y", "sigma_n", "sigma_d"}
    z = json.loads((out / "zero-impedance" / "summary.json").read_text())["feedforward"]
    s = json.loads((out / "stiffness" / "summary.json").read_text())["feedforward"]
    p = json.loads((out / "passivity" / "summary.json").read_text())["feedforward"]
    assert set(z) == set(s) == {"none", "analytic", "gp", "gp-sgn", "gp-sgn+tank"}
    assert set(p) == {"none", "analytic", "gp", "gp-sgn", "viscous-overcomp", "coulomb-overcomp",
                      "gp-sgn+tank", "viscous-overcomp+tank", "coulomb-overcomp+tank"}
    assert all("rms_interaction_torque" in v for v in z.values())
    assert all({"stiffness_slope", "rms_line_error"} <= set(v) for v in s.values())
    assert all(isinstance(v["passive"], bool) and "min_energy" in v and v["decided_by"] for v in p.values())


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
    assert not any(r["decayed"] for r in p["gp-sgn"]["ring_down"])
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
    from scenarios import passivity
    from scenarios.experiments import make_feedforward_for
    from testbed import MalletThrow, Rig

    out, s = reproduced
    rrd = out / "passivity" / "recording.rrd"
    paths = entity_paths(rrd)
    assert {"/power", "/energy", "/theta", "/tau", "/tau_ext"} <= set(paths)
    assert any(p.startswith("/world") for p in paths)
    proto = s["passivity"]["protocol"]
    strikes = tuple(MalletThrow(d["t"], d["speed"], d["side"]) for d in proto["strikes"][0])
    models = {"gp": (load_model(out / "classify" / "model.npz"), None)}
    pr = passivity.passivity_run(Rig(), make_feedforward_for("gp", models), proto["duration_s"], strikes=strikes,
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
