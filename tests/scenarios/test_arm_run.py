"""``sea run arm`` (issue 21 item 5, first part), as the session's ``sea reproduce --quick`` ran it:
the summary agrees with its own recording and figure and keeps the issue's ordering at the
tip, REPORT.md has the arm's section, and a bad seed or scene is refused in one line with
nothing written."""
import json
import subprocess
import sys

import numpy as np
import pytest

from scenarios.report.rrd_format import read_scalars, scalar_paths


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def arm_run(reproduced):
    """The session's `sea reproduce --quick` ran `sea run arm --seed 0` into OUT/arm."""
    out, _ = reproduced
    d = out / "arm"
    return d, json.loads((d / "summary.json").read_text())


def test_the_report_has_the_arms_section(arm_run):
    d, s = arm_run
    text = (d.parent / "REPORT.md").read_text()
    assert "## The two-joint arm" in text and "![arm](arm/arm.png)" in text
    assert f"caught {100 * s['separation']['sem']['caught']:.1f} %" in text
    for name in ("none", "gradient-field", "curl", "curl+tank", "curl+credit"):
        verdict = "passive" if s["passivity"]["passive"][name] else "ACTIVE"
        assert f"| {name} | {verdict} |" in text


def test_the_arms_passivity_keeps_its_planted_verdicts(arm_run):
    """The run's own passivity part (the protocol tests/scenarios/test_arm_passivity.py checks
    in full): the learned gradient field passes every run, the planted curl fails, each tank
    makes it pass."""
    _, s = arm_run
    p = s["passivity"]
    assert p["passive"] == {"none": True, "gradient-field": True, "curl": False, "curl+tank": True,
                            "curl+credit": True}
    assert set(p["runs"]["curl"]) == {"strikes", "wall", "ring-down 1", "ring-down 2"}
    assert max(r["max_violation_J"] for r in p["runs"]["curl"].values()) > 0.1  # J, ten times the tolerance


def test_the_separation_in_the_summary_is_the_recordings(arm_run):
    """kept and caught recomputed from the recorded P(perturbed) and the recorded truth."""
    d, s = arm_run
    _, p = read_scalars(d / "recording.rrd", "/separation/p_perturbed")
    _, truth = read_scalars(d / "recording.rrd", "/separation/truth")
    flagged = p > 0.5
    assert s["separation"]["sem"]["kept"] == pytest.approx(1 - flagged[truth == 0].mean(), abs=1e-12)
    assert s["separation"]["sem"]["caught"] == pytest.approx(flagged[truth == 1].mean(), abs=1e-12)
    assert s["separation"]["samples"] == len(p) == 990
    # and it separates: seed 0 is a tuning seed (at 49.5 s kept 0.997, caught 1.000 measured; the oracle 0.996 / 1.000)
    assert s["separation"]["sem"]["kept"] >= 0.95 and s["separation"]["sem"]["caught"] >= 0.95
    assert s["separation"]["oracle"]["caught"] >= 0.95


def test_the_tip_rendering_keeps_the_issues_order_and_its_numbers_agree(arm_run):
    d, s = arm_run
    rms = s["zero_impedance"]["rms_force_N"]
    assert rms["analytic-exact"] <= rms["gradient-field"] < min(rms["analytic+10%"], rms["analytic-10%"]) < rms["none"]
    k = s["stiffness"]
    K = np.array(k["K_rendered_N_m"])
    w = np.linalg.eigvalsh((K + K.T) / 2)
    assert w == pytest.approx(k["eigenvalues_rendered_N_m"], rel=1e-9)
    assert np.linalg.eigvalsh(np.array(k["K_commanded_N_m"])) == pytest.approx(k["eigenvalues_commanded_N_m"])
    assert np.all(np.abs(k["eigenvalue_errors"]) < 0.05) and abs(k["angle_error_deg"]) < 3.0


def test_the_recording_has_each_joint_and_the_arm_in_3d(arm_run):
    d, _ = arm_run
    paths = set(scalar_paths(d / "recording.rrd"))
    assert {"/joint_1/theta", "/joint_2/theta", "/joint_1/tau", "/joint_2/tau"} <= paths
    assert {f"/zero_impedance/{n}/tip_force" for n in ("none", "gradient-field")} <= paths
    from scenarios.report.rrd_format import entity_paths
    assert "/world/chain/links" in entity_paths(d / "recording.rrd")
    assert (d / "arm.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, named", [(("--seed", "-1"), "--seed must be a non-negative integer"),
                                         (("--model", "nowhere.xml"), "--model: no MJCF scene")])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, named):
    r = _sea("run", "arm", *args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and named in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr and not (tmp_path / "o").exists()
