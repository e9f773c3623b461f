"""A normal (non-editable) install: the wheel carries the MJCF, and ``sea`` runs from
any directory with nothing from the source tree."""
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    (whl,) = out.glob("sea_testbed-*.whl")
    return whl


def test_the_wheel_carries_the_models(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "testbed/models/actuator.xml" in names and "testbed/models/scene.xml" in names
    assert "testbed/models/arm2.xml" in names and "testbed/models/arm2_scene.xml" in names


def test_an_installed_sea_runs_from_another_directory(wheel, tmp_path):
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = dict(os.environ, PYTHONPATH=str(site), MUJOCO_GL="egl")
    probe = subprocess.run([sys.executable, "-c", "import testbed.model as m; print(m.__file__, m.DEFAULT_MODEL_PATH)"],
                           cwd=elsewhere, env=env, capture_output=True, text=True)
    module_file, model_path = probe.stdout.split()
    assert module_file.startswith(str(site)) and model_path.startswith(str(site))  # not the source tree
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "identify", "--quick", "--out", "out"],
                       cwd=elsewhere, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert (elsewhere / "out" / "dataset.npz").is_file() and (elsewhere / "out" / "summary.json").is_file()


def test_a_fresh_venv_installs_the_wheel_and_runs_sea(wheel, tmp_path):
    """A real fresh venv (no --system-site-packages, nothing of this environment):
    ``pip install`` the wheel with its dependencies from the configured indexes, then the
    ``sea`` script runs identify from another directory.  Measured here: venv 3.6 s,
    install 29 s (mujoco, rerun-sdk, scipy, matplotlib, numpy from the local index
    cache / PyPI), the run 3.2 s."""
    import time

    venv = tmp_path / "venv"
    # nothing of this environment: no PYTHONPATH (the source tree's egg-info would make pip
    # think the project is installed already), no active venv
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["MUJOCO_GL"] = "egl"
    t0 = time.perf_counter()
    base = getattr(sys, "_base_executable", sys.executable)
    r = subprocess.run([base, "-m", "venv", str(venv)], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], env=env, capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    install_s = time.perf_counter() - t0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    probe = subprocess.run([str(py), "-c", "import sys, testbed.model as m; print(m.DEFAULT_MODEL_PATH, sys.prefix)"],
                           cwd=elsewhere, env=env, capture_output=True, text=True, timeout=120)
    assert probe.returncode == 0, probe.stderr[-2000:]
    model_path, prefix = probe.stdout.split()
    assert model_path.startswith(str(venv)) and prefix == str(venv)  # the venv's copy, not the source tree
    r = subprocess.run([str(venv / "bin" / "sea"), "run", "identify", "--quick", "--out", "out"], cwd=elsewhere,
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert (elsewhere / "out" / "dataset.npz").is_file() and (elsewhere / "out" / "summary.json").is_file()
    print(f"fresh venv + install {install_s:.1f} s, total {time.perf_counter() - t0:.1f} s")
