"""Fast answers (issue 11, item 8): ``sea --help`` and every bad-input rejection are
decided without importing MuJoCo, scipy, matplotlib, Rerun or the controllers.

Asserted on *which modules are imported* (times depend on the machine; they are
measured by benchmarks/bench_startup.py and stated in docs/cli.md)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("mujoco", "scipy", "matplotlib", "rerun", "controllers", "sklearn")

PROBE = r"""
import contextlib, io, json, sys
from scenarios import cli
err = io.StringIO()
with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
    try:
        status = cli.main(json.loads(sys.argv[1]))
    except SystemExit as exc:
        status = exc.code
print(json.dumps(dict(status=status, err=err.getvalue(),
                      heavy=sorted(m for m in sys.modules if m.split(".")[0] in json.loads(sys.argv[2])))))
"""


def _probe(argv, cwd):
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps(argv), json.dumps(HEAVY)], cwd=cwd,
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


CASES = [
    (["--help"], 0, None),
    (["run", "--help"], 0, None),
    (["run", "identify", "--help"], 0, None),
    (["run", "identify", "--duration", "-3"], 2, "--duration"),
    (["run", "identify", "--duration", "1e9"], 2, "--allow-large"),
    (["run", "identify", "--seed", "-5"], 2, "--seed"),
    (["run", "identify", "--amplitude", "2"], 2, "--amplitude"),
    (["run", "identify", "--out", "full"], 2, "--overwrite"),
    (["run", "classify", "--dataset", "missing.npz"], 2, "missing.npz"),
    (["run", "classify", "--features", "bogus"], 2, "--features"),
    (["run", "zero-impedance", "--feedforward", "magic"], 2, "magic"),
    (["run", "stiffness", "--guard", "moat"], 2, "moat"),
    (["run", "passivity", "--overcomp", "-1"], 2, "--overcomp"),
    (["run", "passivity", "--gp-model", "missing.npz"], 2, "--gp-model"),
    (["export", "missing.npz", "--out", "o"], 2, "no model file"),
    (["reproduce", "--seed", "-1"], 2, "--seed"),
    (["run", "nosuch"], 2, "unknown scenario"),
    (["import", "missing.csv", "--map", "theta=pos,tau=torque", "--out", "o"], 2, "no log file"),
    (["import", "log.txt", "--map", "theta=pos,tau=torque", "--out", "o"], 2, "--format"),
    (["import", "missing.csv", "--map", "theta=pos", "--out", "o"], 2, "--map needs tau"),
]


@pytest.mark.parametrize("argv, status, named", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_help_and_rejections_import_no_numerics(tmp_path, argv, status, named):
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "summary.json").write_text("{}")
    res = _probe(argv, tmp_path)
    assert res["status"] == status, res["err"]
    if named is not None:
        lines = res["err"].strip().splitlines()
        assert len(lines) == 1 and named in lines[0], res["err"]
    assert res["heavy"] == [], f"{' '.join(argv)} imported {sorted({m.split('.')[0] for m in res['heavy']})}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full"]  # nothing written


def test_the_repeated_names_match_their_sources():
    import controllers
    import testbed
    from scenarios import experiments, identify

    assert experiments.GUARD_NAMES == controllers.GUARD_NAMES
    assert experiments.FEEDFORWARD_NAMES == controllers.FEEDFORWARD_NAMES
    assert identify.AMPLITUDE == testbed.ExplorationReference.amplitude


def test_the_lazy_packages_give_the_same_objects():
    import learning
    import learning.classify as classify_module  # the submodule must not shadow the function
    from learning.gp import GaussianProcess

    assert callable(learning.classify) and learning.classify is sys.modules["learning.classify"].classify
    assert classify_module is learning.classify  # as with the eager imports of before
    assert learning.GaussianProcess is GaussianProcess and "GaussianProcess" in dir(learning)
    with pytest.raises(AttributeError):
        learning.no_such_name  # noqa: B018
