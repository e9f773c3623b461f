"""Issue 7's checks on the simulated rig: the verdict catches what oscillates on its own,
passes what is passive, the guard makes the active ones passive, and C7 is shown by a
run that can fail."""
import json
import subprocess
import sys

import numpy as np
import pytest

from controllers import CoulombOvercompensation, NoFeedforward, ViscousOvercompensation
from scenarios.protocols.impedance import DESIGN_MGR, with_tank, make_feedforward_for
from scenarios.protocols.passivity import RING_DOWN_STATES, ring_down
from testbed import Rig


@pytest.fixture(scope="module")
def rig():
    return Rig()


@pytest.mark.parametrize("c", [0.1, 0.2, 0.3])
def test_ring_down_of_coulomb_overcompensation_is_active(rig, c):
    _, v = ring_down(rig, CoulombOvercompensation(DESIGN_MGR, c), 0.2, 0.0)
    assert not v.passive and not v.decayed
    assert v.final_kinetic > 1e-4  # a real self-oscillation, not a near miss of the floor
    # The energy checks begin at rest, here at t = 0 (issue 19, third pass): the ring's
    # initial spring and gravity energy pays for what the loop makes over 6 s at c 0.1
    # and 0.2 (output-strict 0 / 0.0066 J, under tol), so there the decay decides; at
    # c 0.3 the output-strict check sees it too (0.148 J).  (Every interval, before:
    # c 0.2 and 0.3 failed it, c 0.1 by 0.004 J.)
    if c >= 0.3:
        assert not v.dissipation.passive


def test_ring_down_of_viscous_overcompensation_is_active(rig):
    _, v = ring_down(rig, ViscousOvercompensation(0.14), 0.2, 0.0)
    assert not v.passive and v.dissipation.max_violation > 1.0


@pytest.mark.parametrize("state", RING_DOWN_STATES)
def test_ring_down_without_feedforward_passes(rig, state):
    _, v = ring_down(rig, NoFeedforward(), *state)
    assert v.passive and v.decayed and v.settle_time < 3.0


def test_ring_down_with_the_learned_gp_passes_and_gp_sgn_does_not(rig, reproduced):
    from learning import load_model

    out, _ = reproduced
    models = {"gp": (load_model(out / "classify" / "model.npz"), None),
              "gp-sgn": (load_model(out / "classify" / "model_sgn.npz"), None)}
    for state in RING_DOWN_STATES:
        _, v = ring_down(rig, make_feedforward_for("gp", models), *state)
        assert v.passive and v.decayed, state
    _, v = ring_down(rig, make_feedforward_for("gp-sgn", models), 0.2, 0.0)
    assert not v.passive and not v.decayed
    pr, v = ring_down(rig, with_tank(make_feedforward_for("gp-sgn", models), rig), 0.2, 0.0)
    assert v.passive and v.decayed
    assert pr.tank is not None and pr.tank.tank.max() <= 0.05 + 1e-12


def test_guarded_coulomb_overcompensation_decays(rig):
    for state in RING_DOWN_STATES:
        pr, v = ring_down(rig, with_tank(CoulombOvercompensation(DESIGN_MGR, 0.3), rig), *state)
        assert v.passive and v.decayed and v.settle_time < 3.0, state
        assert pr.tank.scale.min() < 1.0  # the guard did act


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def full_run(reproduced, tmp_path_factory):
    """The issue's command with its 10 independent strike sequences, each of 8 strikes (the
    protocol's 24 are `sea reproduce`'s, docs/results.md: a third of the strikes, a third of the
    test's cost, the same verdicts), on the feedforwards whose verdict the tank changes (gp-sgn)
    and C7's (gp); none and coulomb-overcomp are `sea reproduce`'s (test_reproduce.py)."""
    out, _ = reproduced
    d = tmp_path_factory.mktemp("passivity-full") / "o"
    r = _sea("run", "passivity", "--feedforward", "gp,gp-sgn", "--overcomp", "0.2",
             "--guard", "none,tank", "--sequences", "10", "--strikes", "8", "--gp-model", str(out / "classify" / "model.npz"),
             "--gp-sgn-model", str(out / "classify" / "model_sgn.npz"), "--out", str(d), cwd=d.parent)
    assert r.returncode == 0, r.stderr
    return d, json.loads((d / "summary.json").read_text())


def test_full_run_verdicts(full_run):
    d, s = full_run
    f = s["feedforward"]
    assert set(f) == {"gp", "gp-sgn", "gp-sgn+tank"}
    assert s["protocol"]["sequences"] == 10 and s["protocol"]["coulomb_c"] == 0.2
    assert not f["gp-sgn"]["passive"]
    for name in ("gp", "gp-sgn+tank"):
        assert f[name]["passive"], (name, f[name]["decided_by"])
    seqs = f["gp-sgn+tank"]["per_sequence"]
    assert len(seqs) == 10 and all(q["passive"] for q in seqs)
    assert all(r["decayed"] for r in f["gp-sgn+tank"]["ring_down"])
    for name in ("ringdown.png", "tank.png", "c7_wall.png", "passivity_margins.png"):
        assert (d / name).is_file()


def test_c7_correct_potential_passes_and_each_wrong_one_fails(full_run):
    _, s = full_run
    c7 = s["c7"]
    assert c7["erf (correct)"]["passive"]
    for wrong in ("paper as printed", "sign-flipped", "none"):
        assert not c7[wrong]["passive"], wrong
        assert c7[wrong]["max_violation_J"] > 10 * s["tol_J"]
    assert s["feedforward"]["gp"]["wall"]["max_abs_theta"] > 0.9  # the excursion that makes the potential matter


@pytest.mark.parametrize("args, message", [
    (["--overcomp", "-0.1"], "--overcomp must be a finite number >= 0"),
    (["--overcomp", "nan"], "--overcomp must be a finite number >= 0"),
    (["--guard", "magic"], "unknown guard 'magic'"),
    (["--feedforward", "none,analytic", "--guard", "tank"], "position-only"),
])
def test_bad_guard_input(tmp_path, args, message):
    r = _sea("run", "passivity", *args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_bad_guard_input_on_rendering(tmp_path):
    r = _sea("run", "zero-impedance", "--feedforward", "gp", "--guard", "tank", "--out", str(tmp_path / "o"),
             cwd=tmp_path)
    assert r.returncode == 2 and "position-only" in r.stderr and not (tmp_path / "o").exists()


class _NaNAbove:
    """A planted instability: the feedforward commands NaN once the load passes 0.05 rad."""

    name, has_residual = "nan-above", False

    def __call__(self, theta, theta_dot):
        return float("nan") if theta > 0.05 else 0.0

    def position_part(self, theta):
        return 0.0

    def potential(self, theta):
        return 0.0 * theta


def test_a_mujoco_warning_raises_physics_error_in_a_scenario(rig, tmp_path, monkeypatch):
    """MuJoCo answers a NaN command with a warning and zeroes it; the run must not go on as if
    nothing happened (dm_control raises PhysicsError on any warning)."""
    from testbed import PhysicsError

    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the working directory
    with pytest.raises(PhysicsError, match="mjWARN_BADCTRL"):
        ring_down(rig, _NaNAbove(), 0.2, 0.0)
    _, v = ring_down(rig, NoFeedforward(), 0.2, 0.0)  # the same run without the plant passes
    assert v.passive


def test_a_tank_that_only_keeps_books_is_caught(rig):
    """A planted fake guard: it keeps the tank's books but lets the whole residual through,
    with no capacity.  S + T then balances whatever it does, so the strike and wall checks
    pass; the tank running into debt is what shows it (and the ring-down)."""
    from controllers import EnergyTank
    from scenarios.protocols.passivity import RING_DOWN_STATES, TOL, simulate_passivity, verdict, wall_schedule
    from testbed import random_strikes

    class BookkeepingOnly(EnergyTank):
        def __call__(self, theta, theta_dot):
            super().__call__(theta, theta_dot)
            p, r = self._split(theta, theta_dot)
            self._guard_torque = r
            self._log_a[-1], self._log_r[-1] = 1.0, r
            return p + r

    def fake():
        return BookkeepingOnly(CoulombOvercompensation(DESIGN_MGR, 0.2), dt=rig.dt, load_inertia=7.8e-3,
                               mgr=DESIGN_MGR, capacity=1e9, initial=0.05)

    strikes = [simulate_passivity(rig, fake(), 10.6, strikes=random_strikes(10.6, np.random.default_rng(k), n=8))
               for k in range(2)]
    wall = wall_schedule(rig)
    w = simulate_passivity(rig, fake(), len(wall.theta) * rig.dt, wall=wall)
    rings = [ring_down(rig, fake(), *s) for s in RING_DOWN_STATES[:2]]
    v = verdict(strikes, w, rings, TOL)
    assert not v["passive"]
    assert "guard: tank never below -tol" in v["decided_by"]
    assert v["checks"]["strikes: dissipation from every rest"]  # the books alone balance
    assert min(float(r.tank.tank.min()) for r in strikes) < -0.5
    # the real guard on the same runs keeps its tank
    real = [simulate_passivity(rig, with_tank(CoulombOvercompensation(DESIGN_MGR, 0.2), rig), 10.6,
                          strikes=random_strikes(10.6, np.random.default_rng(k), n=8)) for k in range(2)]
    assert min(float(r.tank.tank.min()) for r in real) > -TOL
