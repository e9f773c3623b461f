"""Fast answers (issue 11, item 8): ``sea --help`` and every bad-input rejection are
decided without importing MuJoCo, scipy, matplotlib, Rerun or the controllers.

Asserted on *which modules are imported* (times depend on the machine; they are
measured by benchmarks/bench_startup.py and stated in docs/cli.md)."""
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("mujoco", "scipy", "matplotlib", "rerun", "controllers", "sklearn")
#: lazy packages (lazy_loader): the package itself imports none of its modules, so only its
#: modules count as heavy (a scenario module imports ``controllers`` at its top)
LAZY_SHELLS = ("controllers",)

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
                      heavy=sorted(m for m in sys.modules
                                   if m.split(".")[0] in json.loads(sys.argv[2]) and m not in json.loads(sys.argv[3])))))
"""


def _probe(argv, cwd, heavy=HEAVY):
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps(argv), json.dumps(heavy), json.dumps(LAZY_SHELLS)],
                       cwd=cwd, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


#: argv | exit status | what the one error line must name (blank: nothing asserted)
CASES_TABLE = """
--help                                                | 0 |
run --help                                            | 0 |
run identify --help                                   | 0 |
run identify --duration -3                            | 2 | --duration
run identify --duration 1e9                           | 2 | --allow-large
run identify --seed -5                                | 2 | --seed
run identify --amplitude 2                            | 2 | --amplitude
run identify --out full                               | 2 | --overwrite
run classify --dataset missing.npz                    | 2 | missing.npz
run classify --features bogus                         | 2 | --features
run zero-impedance --feedforward magic                | 2 | magic
run stiffness --guard moat                            | 2 | moat
run passivity --overcomp -1                           | 2 | --overcomp
run passivity --gp-model missing.npz                  | 2 | --gp-model
run arm --help                                        | 0 |
run zero-impedance --robot arm2 --help                | 0 |
run identify --robot arm3                             | 2 | --robot
run identify --robot arm2 --duration 3                | 2 | --duration
run classify --robot arm2 --features nominal          | 2 | --features
run zero-impedance --robot arm2 --speed 0.3           | 2 | --speed
run passivity --robot arm2 --k-imp 5                  | 2 | --k-imp
run stiffness --robot arm2 --K-tip 1,2,3,4            | 2 | symmetric
run stiffness --robot arm2 --K-tip 1,2,2,-4           | 2 | positive definite
run stiffness --robot arm2 --K-tip 1,2                | 2 | --K-tip
run stiffness --K-tip 127.5,39,39,82.5                | 2 | --robot arm2
run identify --robot arm2 --seed -1                   | 2 | --seed
run passivity --robot arm2 --model nowhere.xml        | 2 | --model
export missing.npz --out o                            | 2 | no model file
reproduce --seed -1                                   | 2 | --seed
run nosuch                                            | 2 | unknown scenario
import missing.csv --map theta=pos,tau=torque --out o | 2 | no log file
import log.txt --map theta=pos,tau=torque --out o     | 2 | --format
import missing.csv --map theta=pos --out o            | 2 | --map needs tau
"""
CASES = [(shlex.split(argv), int(status), named.strip() or None)
         for argv, status, named in (row.split("|") for row in CASES_TABLE.strip("\n").splitlines())]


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


# Issue 17, item 11: the slow rejections of the probe (1.2-2.2 s), each decided before numpy
# too (scenarios.payload_switch imports numpy itself), and `sea --help`.
SLOW_BEFORE = [
    (["--help"], 0, None, False),
    (["run", "stiffness", "--b-imp", "-5"], 2, "--b-imp -5.0", False),
    (["export", "empty.npz", "--out", "o"], 2, "is not a model .npz file", False),
    (["run", "payload-switch", "--modes-index", "modes.json"], 2, "gravity_gains_Nm must be a list of numbers", True),
    (["run", "payload-switch", "--modes-index", "other.json"], 2, "is not a mode index", True),
    (["import", "log.csv", "--map", "t=time,theta=pos,tau=torque", "--out", "o"], 2, "no column 'torque'", False),
    # numpy since issue 20: a sweep key's range is read from its config's field (IdentifyConfig's
    # defaults come from testbed.sensors, which imports numpy)
    (["sweep", "spec.toml", "--out", "o"], 2, "fixed.identify.bogus_key: unknown parameter", True),
    # the arm's Config is checked in scenarios.arm, whose numerics are numpy (no scipy, MuJoCo, controllers)
    (["run", "arm", "--seed", "-1"], 2, "--seed must be a non-negative integer", True),
]
INPUTS = {
    "empty.npz": "",
    "modes.json": json.dumps(dict(format="sea-testbed mode index", version=1, n_modes=3, feature_set="augmented",
                                  models=[f"model_mode{k}.npz" for k in range(3)], gravity_gains_Nm=["a", "b", "c"])),
    "other.json": json.dumps(dict(format="something else")),
    "log.csv": "time,pos\n" + "".join(f"{k / 1000!r},0.0\n" for k in range(100)),
    "spec.toml": 'methods = ["sem"]\nseeds = [500]\n\n[fixed]\nidentify.bogus_key = 3\n',
}


@pytest.mark.parametrize("argv, status, named, numpy", SLOW_BEFORE, ids=[" ".join(c[0]) for c in SLOW_BEFORE])
def test_the_slow_rejections_import_no_numerics(tmp_path, argv, status, named, numpy):
    for name, text in INPUTS.items():
        (tmp_path / name).write_text(text)
    res = _probe(argv, tmp_path, HEAVY + ("numpy",))
    assert res["status"] == status, res["err"]
    if named is not None:
        lines = res["err"].strip().splitlines()
        assert len(lines) == 1 and named in lines[0], res["err"]
    heavy = sorted({m.split(".")[0] for m in res["heavy"]})
    assert heavy == (["numpy"] if numpy else []), f"{' '.join(argv)} imported {heavy}"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(INPUTS)  # nothing written


def test_the_repeated_names_match_their_sources():
    import controllers
    import testbed
    from scenarios import identify
    from scenarios.protocols import impedance

    assert impedance.GUARD_NAMES == controllers.GUARD_NAMES
    assert impedance.FEEDFORWARD_NAMES == controllers.FEEDFORWARD_NAMES
    assert identify.AMPLITUDE == testbed.ExplorationReference.amplitude


def test_the_lazy_packages_give_the_same_objects():
    import learning
    import learning.separation  # the front ends' module: its name is no function's
    from learning.gp.regressor import GaussianProcess

    assert callable(learning.classify) and learning.classify is learning.separation.classify
    assert learning.GaussianProcess is GaussianProcess and "GaussianProcess" in dir(learning)
    with pytest.raises(AttributeError):
        learning.no_such_name  # noqa: B018


def test_the_controllers_package_loads_its_modules_on_first_use():
    """``import controllers`` (a scenario module's top) imports none of its modules; each
    name is the object its module defines, the learning names among them."""
    code = ("import sys, controllers; loaded = sorted(m for m in sys.modules if m.startswith('controllers.'));"
            "from controllers import EnergyTank, erf_potential; from controllers.guard import EnergyTank as E;"
            "from learning.potential import erf_potential as e; print(loaded, EnergyTank is E, erf_potential is e)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert r.stdout.split() == ["[]", "True", "True"], r.stderr
    import controllers

    assert set(controllers.__all__) == set(dir(controllers))
    for name in controllers.__all__:
        assert getattr(controllers, name) is not None
    with pytest.raises(AttributeError):
        controllers.no_such_name  # noqa: B018
