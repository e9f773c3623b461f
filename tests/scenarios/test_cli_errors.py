"""Bad input to the experiments: clear one-line errors, nothing run or written."""
import subprocess
import sys

import pytest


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
    monkeypatch.setattr("scenarios.cli.viewer.serve", lambda cmd, env=None: seen.append(cmd) or 0)
    assert cli.main(["view", str(tmp_path)]) == 0
    assert seen[0][-3:] == ["--web-viewer", "--bind", "127.0.0.1"]
    monkeypatch.setenv("DISPLAY", ":0")
    assert cli.main(["view", str(rrd)]) == 0
    assert "--bind" not in seen[1]  # a window where there is a display


# Issue 17, item 8: each bad input of the probe, exactly as found, is one line and exit 2 with
# nothing written (before: warnings and "failed: ..." with exit 1, or Rerun's multi-line errors).

def _refused(r, named, cwd, before=()):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and named in lines[0], r.stderr
    assert "Warning" not in r.stderr and "Traceback" not in r.stderr
    assert sorted(p.name for p in cwd.iterdir()) == sorted(before)  # nothing written


def _dataset_arrays(n=60):
    import numpy as np

    t = np.arange(n) * 0.05
    return dict(t=t, theta=np.sin(t), theta_dot=np.cos(t), theta_ddot=-np.sin(t), tau=0.7 * np.sin(t) + 0.1 * np.cos(t))


def _spoilt_dataset(tmp_path, name, **change):
    import numpy as np

    a = _dataset_arrays()
    a.update({k: f(a[k]) for k, f in change.items()})
    np.savez(tmp_path / name, **a)
    return name


def test_a_dataset_with_tau_times_1e200_is_one_line(tmp_path):
    name = _spoilt_dataset(tmp_path, "big.npz", tau=lambda x: x * 1e200)
    r = _sea("run", "classify", "--dataset", name, "--out", "o", cwd=tmp_path)
    _refused(r, "array 'tau' holds", tmp_path, [name])
    assert "|tau| <= 10000 N m" in r.stderr and name in r.stderr


def test_complex_or_text_theta_is_refused(tmp_path):
    for name, spoil in (("complex.npz", lambda x: x.astype(complex)), ("text.npz", lambda x: x.astype(str))):
        _spoilt_dataset(tmp_path, name, theta=spoil)
    for name, what in (("complex.npz", "complex numbers"), ("text.npz", "text")):
        r = _sea("run", "classify", "--dataset", name, "--out", "o", cwd=tmp_path)
        _refused(r, f"array 'theta' holds {what}", tmp_path, ["complex.npz", "text.npz"])


def _model_file(path, n_features):
    import numpy as np

    from learning import FEATURE_SETS, GaussianProcess, save_model

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (40, n_features))
    names = FEATURE_SETS["nominal" if n_features == 3 else "augmented"]
    gp = GaussianProcess(feature_names=names, optimizer=None).fit(X, np.sin(X[:, 0]))
    save_model(path, gp)
    return path


def test_log_params_800_in_a_model_file_is_one_line_without_warnings(tmp_path):
    import numpy as np

    good = _model_file(tmp_path / "good.npz", 3)
    with np.load(good, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["log_params"] = np.full_like(arrays["log_params"], 800.0)
    np.savez(tmp_path / "lp800.npz", **arrays)
    good.unlink()
    r = _sea("export", "lp800.npz", "--out", "o", cwd=tmp_path)
    _refused(r, "array 'log_params' holds 800", tmp_path, ["lp800.npz"])
    r = _sea("run", "zero-impedance", "--feedforward", "gp", "--gp-model", "lp800.npz", "--out", "o", cwd=tmp_path)
    _refused(r, "|log_params| <= 20", tmp_path, ["lp800.npz"])


@pytest.mark.parametrize("field, value, named", [
    ("gravity_gains_Nm", ["a", "b", "c"], "gravity_gains_Nm must be a list of numbers in N m, got ['a', 'b', 'c']"),
    ("payload_masses_kg", [None], "payload_masses_kg must be a list of numbers in kg, got [None]"),
])
def test_a_modes_index_with_non_numbers_is_one_line(tmp_path, field, value, named):
    import json
    import shutil

    _model_file(tmp_path / "model_mode0.npz", 4)
    for k in (1, 2):
        shutil.copy(tmp_path / "model_mode0.npz", tmp_path / f"model_mode{k}.npz")
    body = dict(format="sea-testbed mode index", version=1, n_modes=3, feature_set="augmented",
                models=[f"model_mode{k}.npz" for k in range(3)], gravity_gains_Nm=[0.72, 1.01, 1.31],
                payload_masses_kg=[0.0, 0.3, 0.6], rigid_body_coefficients=[[0.0] * 6] * 3)
    body[field] = value
    (tmp_path / "modes.json").write_text(json.dumps(body))
    before = sorted(p.name for p in tmp_path.iterdir())
    r = _sea("run", "payload-switch", "--modes-index", "modes.json", "--out", "o", cwd=tmp_path)
    _refused(r, named, tmp_path, before)


def test_import_of_a_binary_file_is_one_line(tmp_path):
    (tmp_path / "log.csv").write_bytes(bytes(range(256)) * 10)
    r = _sea("import", "log.csv", "--map", "theta=pos,tau=torque", "--out", "o", cwd=tmp_path)
    _refused(r, "'log.csv' is not a UTF-8 text CSV (it holds the byte 0x80)", tmp_path, ["log.csv"])


@pytest.mark.parametrize("port", ["99999", "-1"])
def test_view_port_out_of_range_is_one_line(tmp_path, port):
    (tmp_path / "recording.rrd").write_bytes(b"x")
    r = _sea("view", ".", "--web", f"--port={port}", cwd=tmp_path)  # = : "-1" is not taken for a flag
    _refused(r, f"'{port}' is not a TCP port, 0-65535", tmp_path, ["recording.rrd"])
    if port == "-1":
        r = _sea("view", ".", "--web", "--port", port, cwd=tmp_path)  # as the probe typed it
        _refused(r, "--port", tmp_path, ["recording.rrd"])


def test_view_on_a_taken_port_is_one_line(tmp_path):
    import socket

    (tmp_path / "recording.rrd").write_bytes(b"x")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = _sea("view", ".", "--web", "--port", str(port), cwd=tmp_path)
    _refused(r, f"--port {port}: cannot serve on 127.0.0.1:{port} (Address already in use)", tmp_path, ["recording.rrd"])
