"""``sea export``: the learned feedforward as JSON and a C header that a small C program
evaluates as the Python table does (to 1e-9 N m at 1000 points)."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

C_MAIN = r"""
#include <stdio.h>
#include "feedforward.h"
int main(void) {
  double th, thd;
  while (scanf("%lf %lf", &th, &thd) == 2) printf("%.17g\n", sea_ff(th, thd));
  return 0;
}
"""


@pytest.mark.parametrize("model_file, name", [("model_sgn.npz", "gp-sgn"), ("model.npz", "gp")])
def test_the_c_header_evaluates_the_python_table(reproduced, tmp_path, model_file, name):
    from learning import load_model
    from scenarios.protocols.impedance import make_feedforward_for

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler on PATH to build the exported header with")
    out, _ = reproduced
    model = out / "classify" / model_file
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "export", str(model), "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "feedforward.json").read_text())
    assert doc["name"] == name and doc["units"]["tau"] == "N m" and doc["potential_J"] is not None
    (tmp_path / "main.c").write_text(C_MAIN)
    build = subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", "-o", str(tmp_path / "ff"),
                            str(tmp_path / "main.c")], cwd=tmp_path, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-2000:]
    rng = np.random.default_rng(0)
    theta = rng.uniform(-1.9, 1.9, 1000)
    theta_dot = rng.choice([-0.5, -0.01, 0.0, 0.01, 0.5], 1000)  # every sign class and the deadband
    stdin = "\n".join(f"{float(a)!r} {float(b)!r}" for a, b in zip(theta, theta_dot))
    res = subprocess.run([str(tmp_path / "ff")], input=stdin, capture_output=True, text=True)
    c_values = np.array([float(x) for x in res.stdout.split()])
    ff = make_feedforward_for(name, {name: (load_model(model), model)})
    py_values = np.array([ff(float(a), float(b)) for a, b in zip(theta, theta_dot)])
    assert c_values.shape == (1000,)
    np.testing.assert_allclose(c_values, py_values, rtol=0, atol=1e-9)
    if name == "gp-sgn":  # the sign classes really differ: the learned Coulomb band
        band = np.array([ff(float(a), 0.5) - ff(float(a), -0.5) for a in theta[:50]])
        assert np.median(band) > 0.1  # twice the dry friction, about 0.05-0.16 N m each way


def test_export_refuses_a_missing_model(tmp_path):
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "export", str(tmp_path / "no.npz"), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "no model file" in r.stderr and not (tmp_path / "o").exists()
