"""Issue 19's planted grid: the verdict of ``sea run passivity`` judged against a physics
check computed here, apart from the verdict's storage functions and thresholds.

The physics check (``physics``) runs its own experiments on the simulated rig and looks
only at motion and port energy:

* free ring-downs from 8 states (up to 15 rad/s), 8 s each: active when the load has
  not come to rest (RMS theta_dot over the last second above 0.05 rad/s).  The load's
  dry friction (0.05 N m, 0.065 static) stops a passive loop's motion within a few
  seconds whatever the gains (a ring of 2 rad/s in 0.3 s without a restoring field), so
  motion after 8 s is motion the loop keeps up;
* 3 repeated wall cycles (push to 0.8 rad at 0.3 rad/s, hold 0.3 s, release, 4 s free):
  active when a cycle returns more energy to the wall than it took (port energy over
  the cycle below -PHYS_TOL J; the load starts each cycle at rest, where a passive
  system's storage is at its minimum), or when the motion after a release has not
  died out before the next push (RMS theta_dot over its last 0.5 s above 0.05 rad/s).

The verdict uses its own, shorter protocol (2 strike sequences of 8 strikes, the wall
run, the 7 ring-downs of scenarios.passivity, the decay after each wall release).
The full grid is ``benchmarks/eval_passivity_grid.py``; here a subset that holds
every kind of cell: passive and active by physics, saturated, K_imp 0, B_imp 0, each
feedforward and the 50 ms delayed field.
"""
from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from controllers import NoFeedforward

#: J: a wall cycle returning more than this is active by the physics check.
PHYS_TOL = 0.005
#: (theta rad, theta_dot rad/s): none of them is a state of the verdict's ring-downs.
PHYS_STATES = ((0.3, 0.0), (0.8, 0.0), (-0.6, 0.0), (-0.5, 2.0), (0.1, -5.0), (0.0, 10.0), (0.4, -12.0),
               (-0.2, 15.0))
PHYS_RING_S = 8.0
DELAY_S = 0.05


class DelayedField:
    """A user's field: tau = -gain theta(t - delay), sampled once per control step.

    Its position part is the undelayed -gain theta (potential gain/2 theta^2); the delay
    is its residual, which has no potential.  A planted active case: a restoring field
    delayed 50 ms rings after each wall release.
    """

    name, has_residual = "delayed-field", True

    def __init__(self, gain: float = 2.0, delay: float = DELAY_S, dt: float = 1e-3):
        self.gain = float(gain)
        self._past = deque([0.0] * max(1, int(round(delay / dt))), maxlen=max(1, int(round(delay / dt))))
        self._primed = False

    def __call__(self, theta: float, theta_dot: float) -> float:
        if not self._primed:  # the field starts as if the load had been here for the delay
            self._past.extend([theta] * self._past.maxlen)
            self._primed = True
        old = self._past[0]
        self._past.append(theta)
        return -self.gain * old

    def position_part(self, theta: float) -> float:
        return -self.gain * theta

    def potential(self, theta):
        return 0.5 * self.gain * np.asarray(theta, float) ** 2


def _wall_cycles(rig, n=3):
    from testbed import Wall

    leg = Wall.push_and_release(rig.dt, side=-1.0, start=-0.1, depth=0.8, speed=0.3, hold=0.3, after=4.0)
    wall = leg
    for _ in range(n - 1):
        wall = wall + leg
    return wall, len(leg.theta)


def physics(rig, make, K_imp, B_imp) -> dict:
    """The physics check of one cell: {'active': bool, 'why': [...]} and its figures."""
    from scenarios.experiments import impedance
    from testbed import run

    why, figures = [], {}
    for th0, thd0 in PHYS_STATES:
        tr = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), PHYS_RING_S, theta_init=th0, theta_dot_init=thd0)
        v, t = tr.theta_dot, tr.t
        last = float(np.sqrt(np.mean(v[t >= PHYS_RING_S - 1.0] ** 2)))
        figures[f"ring {th0:+.1f},{thd0:+.0f}"] = last
        if last > 0.05:
            why.append(f"ring-down from ({th0}, {thd0}) still moving: RMS {last:.3f} rad/s")
    wall, n_leg = _wall_cycles(rig)
    tr = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), len(wall.theta) * rig.dt, wall=wall)
    v_next = np.append(tr.theta_dot[1:], tr.theta_dot[-1])
    E = np.concatenate([[0.0], np.cumsum(tr.tau_ext[:-1] * 0.5 * (tr.theta_dot[:-1] + v_next[:-1]) * rig.dt)])
    for c in range(3):
        a, b = c * n_leg, min((c + 1) * n_leg, len(E) - 1)
        e_cycle = float(E[b] - E[a])
        tail = float(np.sqrt(np.mean(tr.theta_dot[b - 500:b] ** 2)))
        figures[f"cycle {c} energy J"] = e_cycle
        if e_cycle < -PHYS_TOL:
            why.append(f"wall cycle {c} returned {-e_cycle:.4f} J")
        if tail > 0.05:
            why.append(f"wall cycle {c}: still moving before the next push, RMS {tail:.3f} rad/s")
    return dict(active=bool(why), why=why, figures=figures)


def project_verdict(rig, make, K_imp, B_imp) -> dict:
    """The project's verdict on a lean protocol (the checks of ``sea run passivity``)."""
    from scenarios.passivity import RING_DOWN_STATES, TOL, passivity_run, release_decays, ring_down, verdict, wall_schedule
    from testbed import random_strikes

    gains = dict(K_imp=K_imp, B_imp=B_imp)
    strikes = [passivity_run(rig, make(), 10.6, strikes=random_strikes(10.6, np.random.default_rng(k), n=8), seed=k,
                             **gains) for k in range(2)]
    wall = wall_schedule(rig)
    w = passivity_run(rig, make(), len(wall.theta) * rig.dt, wall=wall, **gains)
    rings = [ring_down(rig, make(), *s, **gains) for s in RING_DOWN_STATES]
    out = verdict(strikes, w, rings, TOL, release_decays(rig, w))
    out["saturated_steps"] = sum(r.saturated for r in strikes) + w.saturated
    out["worst_wall_DI"] = w.energy.interval.max_violation
    return out


def factories(rig, models: dict | None) -> dict:
    """Feedforward label -> factory, the grid's five and the delayed field."""
    from controllers import CoulombOvercompensation, NoFeedforward, ViscousOvercompensation
    from scenarios.experiments import DESIGN_MGR, guarded, make_feedforward_for

    out = {"none": NoFeedforward,
           "coulomb-overcomp 0.2": lambda: CoulombOvercompensation(DESIGN_MGR, 0.2),
           "viscous-overcomp 0.2": lambda: ViscousOvercompensation(0.2),
           "delayed field -2 theta, 50 ms": lambda: DelayedField(dt=rig.dt)}
    if models is not None:
        out["gp"] = lambda: make_feedforward_for("gp", models)
        out["gp-sgn+tank"] = lambda: guarded(make_feedforward_for("gp-sgn", models), rig)
    return out


def cell(rig, make, K_imp, B_imp) -> dict:
    phys, ver = physics(rig, make, K_imp, B_imp), project_verdict(rig, make, K_imp, B_imp)
    return dict(physics_active=phys["active"], verdict_active=not ver["passive"], physics=phys, verdict=ver)


# ------------------------------------------------------------------------- the tests
#: The subset run here: (feedforward, K_imp, B_imp), cells of every kind where the
#: full grid (benchmarks/eval_passivity_grid.py) found the verdict and the physics check
#: agreeing: passive and active by physics, saturated at K_imp 8.5, K_imp 0, B_imp 0,
#: each feedforward.
SUBSET = [
    ("none", 3.5, 0.0), ("none", 3.5, 1.0), ("none", 8.5, 0.3), ("none", 0.0, 1.0),
    ("coulomb-overcomp 0.2", 3.5, 0.1), ("coulomb-overcomp 0.2", 8.5, 0.1),
    ("viscous-overcomp 0.2", 3.5, 0.1), ("viscous-overcomp 0.2", 8.5, 0.3),
    ("gp", 8.5, 1.0), ("gp", 5.0, 0.0), ("gp-sgn+tank", 3.5, 0.1), ("gp-sgn+tank", 8.5, 0.0),
]
#: Cells where the grid found them apart, the target (agreement) not met: the delayed
#: field, whose delay line has a storage the verdict cannot know (docs/passivity.md,
#: "The envelope").
KNOWN_APART = [("delayed field -2 theta, 50 ms", 3.5, 0.1)]
#: Apart with the tank of main (its floor dips below -tol at B_imp >= 0.3 or K_imp >= 5),
#: together with the guard whose horizon follows the gains (``bind_impedance``, issue 19
#: item 2: this cell measured passive by both with it).
GUARD_CELL = ("gp-sgn+tank", 5.0, 0.3)


def _old_guard() -> bool:
    from controllers import EnergyTank

    return not hasattr(EnergyTank, "bind_impedance")


@pytest.fixture(scope="module")
def rig():
    from testbed import Rig

    return Rig()


@pytest.fixture(scope="module")
def models(reproduced):
    from learning import load_model

    out, _ = reproduced
    return {"gp": (load_model(out / "classify" / "model.npz"), None),
            "gp-sgn": (load_model(out / "classify" / "model_sgn.npz"), None)}


class ExcitedAfterWall:
    """Planted: no torque until the load has been past 0.95 rad (a wall push), then a
    negative damper 0.15 theta_dot, more than the loop delivers at K_imp 3.5, B_imp 0.1.
    No free ring-down reaches 0.95 rad, so only what follows a wall release shows it."""

    name, has_residual = "excited-after-wall", True

    def __init__(self):
        self.armed = False

    def __call__(self, theta, theta_dot):
        self.armed = self.armed or abs(theta) > 0.95
        return 0.15 * theta_dot if self.armed else 0.0

    def position_part(self, theta):
        return 0.0

    def potential(self, theta):
        return 0.0 * np.asarray(theta, float)


def test_only_the_release_check_sees_a_field_that_wakes_at_the_wall(rig):
    from scenarios.passivity import RING_DOWN_STATES, passivity_run, release_decays, ring_down, wall_schedule

    rings = [ring_down(rig, ExcitedAfterWall(), *s)[1] for s in RING_DOWN_STATES]
    assert all(v.passive for v in rings)  # it never wakes in a free ring-down
    wall = wall_schedule(rig)
    rel = release_decays(rig, passivity_run(rig, ExcitedAfterWall(), len(wall.theta) * rig.dt, wall=wall))
    assert len(rel) == 2 and not any(r["decayed"] for r in rel), rel
    rel = release_decays(rig, passivity_run(rig, NoFeedforward(), len(wall.theta) * rig.dt, wall=wall))
    assert len(rel) == 2 and all(r["decayed"] for r in rel), rel


@pytest.mark.parametrize("name, K_imp, B_imp", SUBSET + [
    pytest.param(*c, marks=pytest.mark.xfail(strict=True, reason="verdict and physics apart (docs/passivity.md)"))
    for c in KNOWN_APART] + [pytest.param(*GUARD_CELL, marks=pytest.mark.xfail(
        _old_guard(), strict=True, reason="the tank of main dips below -tol here (docs/passivity.md)"))])
def test_verdict_agrees_with_physics(rig, models, name, K_imp, B_imp):
    make = factories(rig, models)[name]
    c = cell(rig, make, K_imp, B_imp)
    assert c["verdict_active"] == c["physics_active"], (
        f"{name} K_imp {K_imp} B_imp {B_imp}: verdict {'active' if c['verdict_active'] else 'passive'} "
        f"({c['verdict']['decided_by']}), physics {'active' if c['physics_active'] else 'passive'} "
        f"({c['physics']['why']})")


def _sea(*args, cwd):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_cli_takes_the_gains_and_records_them_with_saturation(tmp_path):
    """K_imp 8.5 clips the wall push (8.5 N m wanted at 1 rad, 5 available): reported,
    and, with the clipped law's potential, not called active."""
    import json

    r = _sea("run", "passivity", "--feedforward", "none", "--k-imp", "8.5", "--b-imp", "0.3", "--sequences", "1",
             "--strikes", "2", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    p, f = s["protocol"], s["feedforward"]["none"]
    assert (p["K_imp"], p["B_imp"]) == (8.5, 0.3)
    assert p["delivered_damping"]["damping"] == pytest.approx(0.3 - 8.5 * (0.06 / 9 + 1e-3))
    assert f["wall"]["longest_saturated_s"] > 1.0 and sum(f["wall"]["saturated_steps"]) > 1000
    assert f["passive"], f["decided_by"]
    assert len(f["ring_down"]) == 7 and max(abs(r["theta_dot_0"]) for r in f["ring_down"]) >= 10


@pytest.mark.parametrize("args, message", [(["--k-imp", "30"], "not below the series spring"),
                                           (["--b-imp", "-0.1"], "B_imp (N m s/rad) must be >= 0")])
def test_cli_refuses_gains_it_cannot_render(tmp_path, args, message):
    r = _sea("run", "passivity", "--feedforward", "none", *args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
