"""``sea run X --robot arm2`` (issue 21 item 5; docs/arm.md section 13): the 1-DOF commands
dispatch to the arm's runs.  identify --quick writes its summary and a recording with each
joint's series and the arm in 3D; a stiffness the springs cannot render is refused in one
line with nothing written.  The refusals that need no numerics are in test_fast_answers."""
import json
import subprocess
import sys

from scenarios.report.rrd_format import entity_paths, read_scalars, scalar_paths


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_identify_on_the_arm_writes_its_summary_and_recording(tmp_path):
    out = tmp_path / "o"
    r = _sea("run", "identify", "--robot", "arm2", "--quick", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["robot"] == "arm2" and s["scenario"] == "identify" and s["identification_s"] == 24.75
    assert s["result"]["samples"] == 495 and 0 < s["result"]["perturbed"] < 495  # 20 Hz, pushes on (half of 49.5 s)
    rec = out / "recording.rrd"
    paths = set(scalar_paths(rec))
    assert {f"/joint_{j}/{c}" for j in (1, 2) for c in ("theta", "theta_dot", "tau_meas", "tau_ext")} <= paths
    assert "/world/chain/links" in entity_paths(rec)
    # the recorded joint angles cover the summary's range (the samples are the filtered 20 Hz of them)
    for j, (lo, hi) in enumerate(s["result"]["theta_range_rad"], start=1):
        _, theta = read_scalars(rec, f"/joint_{j}/theta")
        assert theta.min() <= lo + 0.02 and theta.max() >= hi - 0.02


def test_a_tip_stiffness_the_springs_cannot_render_is_refused_and_nothing_written(tmp_path):
    r = _sea("run", "stiffness", "--robot", "arm2", "--K-tip", "5000,0,0,5000", "--out", str(tmp_path / "o"),
             cwd=tmp_path)
    assert r.returncode == 2 and "--K-tip" in r.stderr and "springs" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
