"""Bad input to the experiments: clear one-line errors, nothing run or written."""
import subprocess
import sys


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_unknown_feedforward_name(tmp_path):
    r = _sea("run", "zero-impedance", "--feedforward", "magic", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "unknown feedforward 'magic'" in r.stderr and "none, analytic" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "o").exists()


def test_viscous_overcomp_not_offered_for_rendering(tmp_path):
    r = _sea("run", "stiffness", "--feedforward", "viscous-overcomp", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "unknown feedforward" in r.stderr


def test_k_imp_above_spring_stiffness(tmp_path):
    r = _sea("run", "stiffness", "--k-imp", "31", "--feedforward", "none", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "series spring stiffness" in r.stderr
    assert not (tmp_path / "o").exists()


def test_model_file_that_does_not_match_the_features(reproduced, tmp_path):
    out, _ = reproduced
    wrong = out / "classify" / "model_sgn.npz"  # 4 features, given where 3 are needed
    r = _sea("run", "zero-impedance", "--feedforward", "gp", "--gp-model", str(wrong),
             "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "needs 3" in r.stderr and "Traceback" not in r.stderr
    assert not list((tmp_path / "o").glob("*"))


def test_missing_model_file(tmp_path):
    r = _sea("run", "passivity", "--feedforward", "gp", "--gp-model", str(tmp_path / "none.npz"),
             "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "no model file" in r.stderr


def test_classify_rejects_a_bad_dataset(tmp_path):
    import numpy as np

    bad = tmp_path / "bad.npz"
    n = 50
    np.savez(bad, t=np.arange(n) * 0.05, theta=np.r_[np.nan, np.zeros(n - 1)], theta_dot=np.zeros(n),
             theta_ddot=np.zeros(n), tau=np.zeros(n))
    r = _sea("run", "classify", "--dataset", str(bad), "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "theta" in r.stderr and "NaN" in r.stderr.replace("nan", "NaN")
    assert not list((tmp_path / "o").glob("*"))


def test_help_lists_scenarios(tmp_path):
    r = _sea("--help", cwd=tmp_path)
    assert r.returncode == 0 and "reproduce" in r.stdout
    r = _sea("run", "--help", cwd=tmp_path)
    assert "zero-impedance" in r.stdout


def test_sigterm_mid_run_is_one_line_and_leaves_no_temporary_files(tmp_path):
    import signal
    import time

    out = tmp_path / "o"
    # full length, about 10 s of runs: the signal lands inside them
    p = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "run", "passivity", "--feedforward",
                          "none,analytic,coulomb-overcomp", "--guard", "none", "--out", str(out)], cwd=tmp_path,
                         stderr=subprocess.PIPE, text=True)
    time.sleep(4.0)  # past the imports, inside the runs
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err
    assert err.strip().splitlines() == ["sea run passivity: interrupted, nothing written"]
    assert not out.exists() and list(tmp_path.iterdir()) == []  # no out dir, no staging dir


def test_view_without_a_display_serves_on_localhost_only(tmp_path, monkeypatch):
    from scenarios import cli

    rrd = tmp_path / "recording.rrd"
    rrd.write_bytes(b"x")
    seen = []
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("scenarios.viewer.serve", lambda cmd, env=None: seen.append(cmd) or 0)
    assert cli.main(["view", str(tmp_path)]) == 0
    assert seen[0][-3:] == ["--web-viewer", "--bind", "127.0.0.1"]
    monkeypatch.setenv("DISPLAY", ":0")
    assert cli.main(["view", str(rrd)]) == 0
    assert "--bind" not in seen[1]  # a window where there is a display
