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
