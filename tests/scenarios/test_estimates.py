"""Size estimates before a run (issue 11, item 3) and degenerate datasets refused."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from learning import Dataset, DatasetError, save_dataset
from scenarios.cli import estimate
from scenarios.classify import ClassifyConfig
from scenarios.cli.common import UsageError
from scenarios.identify import IdentifyConfig

ROOT = Path(__file__).resolve().parents[2]
MB = 1024**2


def test_the_stated_model_in_closed_form():
    e = estimate.identify_estimate(100.0)
    assert e.samples == 2000
    assert e.memory_bytes == pytest.approx(250 * MB + 100 * MB)
    assert e.time_s == pytest.approx(3.5 + 2.0)
    c = estimate.classify_estimate(1000)
    assert c.memory_bytes == pytest.approx(220 * MB + 150e6) and c.time_s == pytest.approx(3.5 + 44.0)
    big = estimate.classify_estimate(3000)  # projected SEM iterations above 1000 samples
    assert big.memory_bytes == pytest.approx(220 * MB + 150e6 + 35 * 8e6)
    assert big.time_s == pytest.approx(3.5 + 44.0 + 2.5e-10 * 26e9)


def test_the_limits_sit_where_stated(monkeypatch):
    monkeypatch.setattr(estimate, "memory_limit", lambda: 2.0 * 1024**3)
    # classify: memory 2 GiB at n = sqrt((2 GiB - 220 MiB - 150e6) / 35 + 1e6) = 7175;
    # 600 s at n = ((600 - 47.5) / 2.5e-10 + 1e9)^(1/3) = 13030
    estimate.check(estimate.classify_estimate(7170), False)
    with pytest.raises(UsageError, match="2,048 MB"):
        estimate.check(estimate.classify_estimate(7180), False)
    with pytest.raises(UsageError, match="10 min and 2,048 MB"):
        estimate.check(estimate.classify_estimate(13100), False)
    estimate.check(estimate.classify_estimate(13100), True)
    # identify: memory bound, (2048 - 250) s
    estimate.check(estimate.identify_estimate(1790.0), False)
    with pytest.raises(UsageError, match="--allow-large"):
        estimate.check(estimate.identify_estimate(1810.0), False)


def test_a_small_machine_lowers_the_memory_limit(monkeypatch):
    monkeypatch.setattr(os, "sysconf", lambda k: {"SC_PHYS_PAGES": 100_000, "SC_PAGE_SIZE": 4096}[k])
    assert estimate.memory_limit() == pytest.approx(100_000 * 4096 / 2)  # 195 MB: half the RAM
    with pytest.raises(UsageError, match="195 MB"):
        IdentifyConfig()  # even the default run's 275 MB is too much there
    assert IdentifyConfig(allow_large=True).duration == 24.75


def test_the_cli_refuses_a_huge_run_in_one_line_writing_nothing(tmp_path):
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "identify", "--duration", "1e9", "--out",
                        str(tmp_path / "o")], cwd=tmp_path, capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1
    assert "estimated about 20000000000 samples" in lines[0] and "--allow-large" in lines[0]
    assert list(tmp_path.iterdir()) == []


def _dataset(**override):
    t = np.arange(200) * 0.05
    cols = dict(t=t, theta=np.sin(t), theta_dot=np.cos(t), theta_ddot=-np.sin(t), tau=0.7 * np.sin(t))
    cols.update(override)
    return Dataset(meta={}, **cols)


@pytest.mark.parametrize("column, value, named", [
    ("theta_dot", np.zeros(200), "theta_dot, sgn_theta_dot are constant"),
    ("theta_ddot", np.full(200, 0.5), "theta_ddot is constant"),
    ("tau", np.full(200, 0.7), "tau is constant"),
    ("theta_dot", np.abs(np.cos(np.arange(200) * 0.05)) + 0.1, "sgn_theta_dot is constant"),
])
def test_a_constant_feature_is_refused_naming_it(tmp_path, column, value, named):
    save_dataset(tmp_path / "d.npz", _dataset(**{column: value}))
    with pytest.raises(DatasetError, match=named):
        ClassifyConfig(dataset=tmp_path / "d.npz")


def test_a_varying_dataset_passes_the_feature_check(tmp_path):
    save_dataset(tmp_path / "d.npz", _dataset())
    assert ClassifyConfig(dataset=tmp_path / "d.npz").dataset == tmp_path / "d.npz"


def test_the_experiments_simulated_seconds_are_what_they_simulate():
    """The estimate's count of simulated seconds against the runs' own trajectories."""
    from scenarios.passivity import PassivityConfig, run_passivity
    from scenarios.stiffness import StiffnessConfig, run_stiffness
    from scenarios.zero_impedance import ZeroImpedanceConfig, run_zero_impedance

    z = ZeroImpedanceConfig(feedforward="none,analytic", cycles=1)
    assert z.n_runs == 2 and z.simulated_seconds() == pytest.approx(2 * 10.9)
    zr = run_zero_impedance(z)
    assert sum(len(r.traj.t) for r in zr.runs.values()) * 1e-3 == pytest.approx(z.simulated_seconds(), abs=0.01)
    s = StiffnessConfig(feedforward="none", cycles=1)
    sr = run_stiffness(s)
    assert sum(len(r.traj.t) for r in sr.runs.values()) * 1e-3 == pytest.approx(s.simulated_seconds(), abs=0.01)
    p = PassivityConfig(feedforward="none", guard="none", strikes=1, sequences=1)
    pr = run_passivity(p)
    simulated = (sum(len(x.traj.t) for runs in pr.runs.values() for x in runs)
                 + sum(len(w.traj.t) for w in pr.walls.values())
                 + sum(len(rr[0].traj.t) for rings in pr.rings.values() for rr in rings)
                 + sum(len(x.traj.t) for probes in pr.probes.values() for x in probes)) * 1e-3
    assert simulated == pytest.approx(p.simulated_seconds(), rel=0.02)


def test_a_huge_passivity_run_is_refused_naming_the_flag(tmp_path):
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "passivity", "--strikes", "100000",
                        "--feedforward", "none", "--out", str(tmp_path / "o")], cwd=tmp_path, capture_output=True,
                       text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert r.returncode == 2 and "--allow-large" in r.stderr and "runs, 1,200" in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []
