"""``sea import`` (issue 11, item 10): a simulated run written as a lab would log it, CSV
or ROS 2 MCAP, at any rate and with gaps, turned back into the dataset ``identify``
made of the same run.

Stated tolerances (docs/cli.md section 8): a 1 kHz log on the rig's grid gives the
identify dataset bit for bit (CSV with repr floats; MCAP up to the 1 ns stamps, so t to
1e-12 s); a 250 Hz log agrees to 1e-4 rad, 5e-3 rad/s, 0.1 rad/s^2, 1e-2 N m (tau),
1e-3 N m (tau_ext), with every label equal.
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from learning import load_dataset
from scenarios.identify import IdentifyConfig, run_identify

ROOT = Path(__file__).resolve().parents[2]
MAP = "t=time,theta=pos,tau=torque,tau_ext=force"
JOINT_STATE = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""


@pytest.fixture(scope="module")
def run():
    return run_identify(IdentifyConfig(seed=1, duration=8.0, passes=1))


def _csv(path: Path, traj, idx, t=None):
    t = traj.t[idx] if t is None else t
    rows = zip(t, traj.theta_meas[idx], traj.tau_meas[idx], traj.tau_ext[idx])
    path.write_text("time,pos,torque,force\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r},{float(d)!r}\n"
                                                         for a, b, c, d in rows))
    return path


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)


def _same(d, ref, tol):
    n = len(d.t)
    for k, atol in tol.items():
        np.testing.assert_allclose(getattr(d, k), getattr(ref, k)[:n], rtol=0, atol=atol, err_msg=k)
    np.testing.assert_array_equal(d.label, ref.label[:n])


def test_a_1khz_csv_gives_the_identify_dataset_bit_for_bit(run, tmp_path):
    log = _csv(tmp_path / "log.csv", run.traj, np.arange(len(run.traj.t)))
    r = _sea("import", str(log), "--map", MAP, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    d = load_dataset(tmp_path / "o" / "dataset.npz")
    assert len(d.t) == len(run.dataset.t) == 160
    for k in ("t", "theta", "theta_dot", "theta_ddot", "tau", "tau_ext", "label"):
        np.testing.assert_array_equal(getattr(d, k), getattr(run.dataset, k), err_msg=k)
    assert d.meta["source"] == "sea import" and d.meta["rate_hz"] == 20.0


def test_a_250hz_csv_agrees_to_the_stated_tolerance(run, tmp_path):
    log = _csv(tmp_path / "log.csv", run.traj, np.arange(0, len(run.traj.t), 4))
    r = _sea("import", str(log), "--map", MAP, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    d = load_dataset(tmp_path / "o" / "dataset.npz")
    assert len(d.t) == 159  # the log ends at 7.996 s: the last 20 Hz window is incomplete
    np.testing.assert_array_equal(d.t, run.dataset.t[:159])
    _same(d, run.dataset, dict(theta=1e-4, theta_dot=5e-3, theta_ddot=0.1, tau=1e-2, tau_ext=1e-3))


def test_a_gap_is_refused_or_split(run, tmp_path):
    idx = np.r_[0:3000, 3500:8000]  # 0.5 s missing
    log = _csv(tmp_path / "log.csv", run.traj, idx)
    r = _sea("import", str(log), "--map", MAP, "--out", str(tmp_path / "o"), cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "1 gaps (2.999-3.500 s)" in lines[0] and "--gaps split" in lines[0]
    assert not (tmp_path / "o").exists()
    r = _sea("import", str(log), "--map", MAP, "--gaps", "split", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    a, b = (load_dataset(tmp_path / "o" / f"dataset-{k:02d}.npz") for k in (0, 1))
    assert len(a.t) == 60 and len(b.t) == 90  # 3.0 s and 4.5 s of log on the 1 ms grid
    np.testing.assert_array_equal(a.t, run.dataset.t[:60])  # the first stretch is on identify's grid
    # away from the cut (the filter's half width, 0.05 s) the samples are identify's own; the
    # last one's window reaches into the gap, where the filter fits the edge instead
    for k in ("theta", "theta_dot", "theta_ddot", "tau", "tau_ext", "label"):
        np.testing.assert_array_equal(getattr(a, k)[:59], getattr(run.dataset, k)[:59], err_msg=k)
    assert np.allclose(np.diff(b.t), 0.05) and b.t[0] == pytest.approx(3.5 + 0.025)


@pytest.mark.parametrize("argv, named", [
    (["--map", "theta=pos"], "--map needs tau"),
    (["--map", "theta=pos,tau=nosuch"], "no column 'nosuch'"),
    (["--map", "theta=pos,tau=torque,speed=x"], "SIGNAL one of"),
    (["--map", "theta=pos,tau=torque", "--format", "mcap"], "is not /topic:field"),
    (["--map", "theta=/js:position[0],tau=/tau:data", "--format", "mcap"], "not a readable ROS 2 MCAP log"),
])
def test_bad_input_is_one_line_naming_it(run, tmp_path, argv, named):
    log = _csv(tmp_path / "log.csv", run.traj, np.arange(0, 400))
    r = _sea("import", str(log), *argv, "--out", str(tmp_path / "o"), cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and named in lines[0], r.stderr
    assert not (tmp_path / "o").exists()


def test_a_slow_log_and_a_text_cell_are_refused(run, tmp_path):
    log = _csv(tmp_path / "slow.csv", run.traj, np.arange(0, len(run.traj.t), 20))  # 50 Hz
    r = _sea("import", str(log), "--map", MAP, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "50 Hz" in r.stderr and "at least 100 Hz" in r.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("time,pos,torque,force\n0,0,0,0\n0.001,high,0,0\n")
    r = _sea("import", str(bad), "--map", MAP, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "line 3: column 'pos' holds 'high'" in r.stderr
    assert not (tmp_path / "o").exists()


def test_a_ros2_mcap_log_gives_the_identify_dataset(run, tmp_path):
    pytest.importorskip("mcap_ros2.writer", reason="the [mcap] extra is not installed")
    from mcap_ros2.writer import Writer

    tr, stamp0 = run.traj, 1_700_000_000 * 10**9
    path = tmp_path / "log.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        fl = w.register_msgdef("std_msgs/msg/Float64", "float64 data")
        for a, b, c, d in zip(tr.t, tr.theta_meas, tr.tau_meas, tr.tau_ext):
            ns = stamp0 + int(round(a * 1e9))
            stamp = {"sec": ns // 10**9, "nanosec": ns % 10**9}
            # the header stamp counts, not the log time (0.3 ms late here)
            w.write_message("/joint_states", js, {"header": {"stamp": stamp, "frame_id": ""}, "name": ["load"],
                                                  "position": [float(b)], "velocity": [], "effort": []},
                            log_time=ns + 300_000, publish_time=ns)
            w.write_message("/sea/torque", fl, {"data": float(c)}, log_time=ns, publish_time=ns)
            w.write_message("/ft/torque", fl, {"data": float(d)}, log_time=ns, publish_time=ns)
        w.finish()
    r = _sea("import", str(path), "--map", "theta=/joint_states:position[0],tau=/sea/torque:data,"
             "tau_ext=/ft/torque:data", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    d = load_dataset(tmp_path / "o" / "dataset.npz")
    assert len(d.t) == 160 and d.meta["start_stamp_ns"] == stamp0
    np.testing.assert_allclose(d.t, run.dataset.t, rtol=0, atol=1e-12)
    for k in ("theta", "theta_dot", "theta_ddot", "tau", "tau_ext", "label"):
        np.testing.assert_array_equal(getattr(d, k), getattr(run.dataset, k), err_msg=k)


# Issue 17, item 10: unclean data is refused in one line naming the row and column (exit 2,
# nothing written); before, theta x 1e300 was written (exit 0), a BOM hid the header, rows out
# of time order were sorted silently and ragged rows accepted.

def _refused(r, tmp_path, named, files):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and named in lines[0], r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == files  # nothing written


def _rows(run, n=2400):
    tr = run.traj
    return [f"{float(a)!r},{float(b)!r},{float(c)!r},{float(d)!r}"
            for a, b, c, d in zip(tr.t[:n], tr.theta_meas[:n], tr.tau_meas[:n], tr.tau_ext[:n])]


def test_theta_times_1e300_is_refused_naming_line_and_column(run, tmp_path):
    tr, n = run.traj, 2400
    body = "".join(f"{float(a)!r},{float(b) * 1e300!r},{float(c)!r},{float(d)!r}\n"
                   for a, b, c, d in zip(tr.t[:n], tr.theta_meas[:n], tr.tau_meas[:n], tr.tau_ext[:n]))
    (tmp_path / "log.csv").write_text("time,pos,torque,force\n" + body)
    r = _sea("import", "log.csv", "--map", MAP, "--out", "o", cwd=tmp_path)
    first = 2 + int(np.flatnonzero(np.abs(tr.theta_meas[:n] * 1e300) > 1e3)[0])
    _refused(r, tmp_path, f"'log.csv' column 'pos' (theta) holds", ["log.csv"])
    assert f"at line {first}, past the bound |theta| <= 1000 rad" in r.stderr


def test_a_utf8_bom_is_stripped(run, tmp_path):
    """Excel's 'CSV UTF-8' starts with EF BB BF; the header then reads, and the dataset is the
    one of the same log without it (the planted pass beside the refusals)."""
    text = "time,pos,torque,force\n" + "\n".join(_rows(run)) + "\n"
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + text.encode())
    (tmp_path / "plain.csv").write_text(text)
    for name in ("bom", "plain"):
        r = _sea("import", f"{name}.csv", "--map", MAP, "--out", f"o-{name}", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    a, b = (load_dataset(tmp_path / f"o-{k}" / "dataset.npz") for k in ("bom", "plain"))
    assert len(a.t) == 48
    for k in ("t", "theta", "theta_dot", "theta_ddot", "tau", "tau_ext", "label"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)


def test_rows_out_of_time_order_are_refused_not_sorted(run, tmp_path):
    rows = _rows(run)
    rows[100], rows[101] = rows[101], rows[100]
    (tmp_path / "log.csv").write_text("time,pos,torque,force\n" + "\n".join(rows) + "\n")
    r = _sea("import", "log.csv", "--map", MAP, "--out", "o", cwd=tmp_path)
    _refused(r, tmp_path, "'log.csv' line 103: t = 0.1 s is earlier than line 102 (0.101 s)", ["log.csv"])
    assert "time order" in r.stderr


def test_a_ragged_row_is_refused(run, tmp_path):
    rows = _rows(run)
    rows[50] = rows[50].rsplit(",", 1)[0]  # the force cell is missing, comma and all
    (tmp_path / "log.csv").write_text("time,pos,torque,force\n" + "\n".join(rows) + "\n")
    r = _sea("import", "log.csv", "--map", MAP, "--out", "o", cwd=tmp_path)
    _refused(r, tmp_path, "'log.csv' line 52 has 3 cells but the header 4: a ragged row", ["log.csv"])


def test_an_infinite_cell_is_refused_and_an_empty_one_is_a_missing_sample(run, tmp_path):
    rows = _rows(run)
    rows[30] = rows[30].split(",")[0] + ",,0.1,0.0"  # empty pos: a missing sample, accepted
    (tmp_path / "gap.csv").write_text("time,pos,torque,force\n" + "\n".join(rows) + "\n")
    r = _sea("import", "gap.csv", "--map", MAP, "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows[40] = rows[40].split(",")[0] + ",inf,0.1,0.0"
    (tmp_path / "inf.csv").write_text("time,pos,torque,force\n" + "\n".join(rows) + "\n")
    r = _sea("import", "inf.csv", "--map", MAP, "--out", "o2", cwd=tmp_path)
    _refused(r, tmp_path, "'inf.csv' column 'pos' (theta) has 1 non-finite value(s) (NaN or inf, the first at line 42)",
             ["gap.csv", "inf.csv", "o"])


def test_log_channel_refuses_samples_out_of_order():
    from testbed.logs import LogChannel, LogError

    with pytest.raises(LogError, match=r"sample 2 \(t = 0.001 s\) is not after sample 1 \(t = 0.002 s\)"):
        LogChannel("theta", [0.0, 0.002, 0.001], [0.0, 0.1, 0.2])
    assert LogChannel("theta", [0.0, 0.001, np.nan, 0.002], [0.0, 0.1, 0.5, 0.2]).t.tolist() == [0.0, 0.001, 0.002]
