"""Issue 19's planted grid: the verdict of ``sea run passivity`` judged against a physics
check computed here, apart from the verdict's storage functions and thresholds.

The physics check (``physics``) runs its own experiments on the simulated rig and looks
only at motion and port energy:

* free ring-downs from 8 states (up to 15 rad/s), 8 s each: active when the load is
  still moving over the last second (RMS theta_dot above 0.05 rad/s) and that motion is
  not dying out (it keeps more than DECAY_RATIO of its RMS speed of 3 s earlier), judged
  again after PHYS_RING_LONG_S (40 s) when 8 s leave it undecided.  The
  load's dry friction (0.05 N m, 0.065 static) stops a plain passive loop within a few
  seconds; a guard that hands back 90 % of the measured dissipation (gp-sgn+tank)
  slows that tenfold, but its motion still dies out, while a loop that keeps its
  motion up holds its amplitude;
* 3 repeated wall cycles (push to 0.8 rad at 0.3 rad/s, hold 0.3 s, release, 4 s free):
  active when a cycle returns more energy to the wall than it took (port energy over
  the cycle below -PHYS_TOL J; the load starts each cycle at rest, where a passive
  system's storage is at its minimum), or when the motion after a release is still
  there before the next push and not dying out (the same rule over 0.5 s windows 2 s
  apart, and when that leaves it undecided, over 1 s windows 3 s apart at the end of the
  same cycles with that release followed on for PHYS_RING_LONG_S: plain impedance at K_imp 3.5, B_imp 0 still rings at 4.4 rad/s RMS 4 s after a
  release, and comes to rest 6 s after it; gp-sgn+tank at K_imp 1, B_imp 0 at 9 s);
* closed cycles of a driven probe pinned to the contact site, 3 each at three
  amplitudes and speeds (PROBES): active when a probe's cycles return more than
  INTERNAL_MAX + PHYS_TOL to it in all.  Each cycle starts and ends in the same state
  of the load (at rest, pinned at +amplitude), so the load's energy and any potential
  of theta are the same; what a passive system can return over them is at most the
  energy its controller holds inside, which no controller of the grid holds more of
  than INTERNAL_MAX (the tank's capacity; gp-sgn+tank at K_imp 1, B_imp 0 returns
  0.011 J a cycle to the slow probe while its tank drains from 0.047 to 0.006 J).
  The slow probe (+-0.1 rad at 0.04 rad/s) is the environment a load driven into its
  joint limit needs: a feedforward that pushes the load along its motion (coulomb
  over-compensation at K_imp 0) sends it into the stop in a ring-down, where it
  rests, and the energy it made went into the joint limit and the damper; a yielding
  environment (a probe slower than the load would run) receives that energy at the
  port.  The two faster ones (+-0.3 rad at 4 rad/s, +-0.6 rad at 8 rad/s, unsaturated
  at K_imp 8.5 and 5) find negative damping below the load's mode, which a free
  ring-down at the mode cannot show: a field delayed 50 ms pushes back like a
  negative damper of up to 2 x 0.05 N m s/rad at low frequency.

The verdict uses its own, shorter protocol (2 strike sequences of 8 strikes, the wall
run, the 7 ring-downs of scenarios.passivity, the decay after each wall release, and its
own closed probe cycles, scenarios.protocols.probe_cycles, at other amplitudes and speeds than
PROBES), with its interval checks beginning at rest.
The full grid is ``benchmarks/eval_passivity_grid.py``; here a subset that holds
every kind of cell: passive and active by physics, saturated, K_imp 0, B_imp 0, each
feedforward and the 50 ms delayed field.
"""
from __future__ import annotations

import numpy as np
import pytest

from controllers import NoFeedforward

#: J: a wall or probe cycle returning more than this is active by the physics check.
PHYS_TOL = 0.005
#: (theta rad, theta_dot rad/s): none of them is a state of the verdict's ring-downs.
PHYS_STATES = ((0.3, 0.0), (0.8, 0.0), (-0.6, 0.0), (-0.5, 2.0), (0.1, -5.0), (0.0, 10.0), (0.4, -12.0),
               (-0.2, 15.0))
PHYS_RING_S = 8.0
#: s: a ring still moving and not dying out at PHYS_RING_S is followed this long, and judged again at its
#: end: gp-sgn+tank at K_imp 3.5, B_imp 0 (classify's seed-0 models, three passes) from 0.8 rad keeps 0.86
#: of its RMS speed over 3 s at 8 s, yet its amplitude falls linearly and it rests from 30 s; the same after a
#: wall release (10.0 against 10.6 rad/s 4 s after it). Followed on, each comes to rest.
PHYS_RING_LONG_S = 40.0
#: Motion still there at the end is kept up by the loop unless it has fallen below
#: this share of its RMS speed of 3 s (ring-downs) or 2 s (after a wall release) earlier.
DECAY_RATIO = 0.8
#: The probes' closed cycles: (amplitude rad, speed rad/s).
PROBES = ((0.1, 0.04), (0.3, 4.0), (0.6, 8.0))
#: J: the most energy a grid controller holds inside (the guard's tank capacity,
#: scenarios.protocols.impedance.TANK_CAPACITY); the probe's cycles must return more to be active.
INTERNAL_MAX = 0.05
DELAY_S = 0.05


def delayed_field(dt: float):
    """The planted user field: -2 theta seen 50 ms late (``controllers.DelayedField``),
    its undelayed form declared as the position part (potential theta^2), the delay its
    residual, the delay line booked (Lipschitz bound 2 N m/rad)."""
    from controllers import DelayedField, FieldFeedforward

    return FieldFeedforward(DelayedField(lambda th: -2.0 * th, delay=DELAY_S, dt=dt, lipschitz=2.0),
                            name="delayed-field", position_part=lambda th: -2.0 * th,
                            potential=lambda th: np.asarray(th, float) ** 2)


def _wall_cycles(rig, n=3, last_after=4.0):
    """n push-and-release legs with 4 s free after each, the last with ``last_after`` s free."""
    from testbed import Wall

    def leg(after):
        return Wall.push_and_release(rig.dt, side=-1.0, start=-0.1, depth=0.8, speed=0.3, hold=0.3, after=after)

    wall = leg(4.0) if n > 1 else leg(last_after)
    for k in range(1, n):
        wall = wall + (leg(4.0) if k < n - 1 else leg(last_after))
    return wall, len(leg(4.0).theta)


def _rms(v) -> float:
    return float(np.sqrt(np.mean(np.asarray(v) ** 2)))


def _kept_up(v, t, end: float, window: float, back: float) -> tuple[bool, float, float]:
    """(still moving and not dying out, RMS over the window ending at ``end``, RMS ``back`` s earlier)."""
    last = _rms(v[(t > end - window) & (t <= end)])
    before = _rms(v[(t > end - back - window) & (t <= end - back)])
    return last > 0.05 and last > DECAY_RATIO * before, last, before


def _port_energy(tr, dt):
    v_next = np.append(tr.theta_dot[1:], tr.theta_dot[-1])
    return np.concatenate([[0.0], np.cumsum(tr.tau_ext[:-1] * 0.5 * (tr.theta_dot[:-1] + v_next[:-1]) * dt)])


def _probe_cycles(rig, make, K_imp, B_imp, A, speed, why, figures) -> None:
    from scenarios.protocols.impedance import impedance
    from testbed import ProbeDrive, run

    probe = ProbeDrive.sweep((0.0, A, -A, A, -A, A, -A, A), speed, rig.dt, ramp=min(0.2, 0.5 * A / speed))
    tr = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), len(probe.theta) * rig.dt, probe=probe)
    E = _port_energy(tr, rig.dt)
    at_top = np.flatnonzero(probe.theta == A)
    starts = at_top[np.concatenate([[True], np.diff(at_top) > 1])]  # the first sample of each dwell at +A
    returned = [float(E[a] - E[b]) for a, b in zip(starts[:-1], starts[1:])]
    figures[f"probe {A:g} rad {speed:g} rad/s: cycle energies J"] = [-x for x in returned]
    if sum(returned) > INTERNAL_MAX + PHYS_TOL:
        why.append(f"probe +-{A:g} rad at {speed:g} rad/s: the cycles return {sum(returned):.4f} J "
                   f"({', '.join(f'{x:.4f}' for x in returned)})")


def physics(rig, make, K_imp, B_imp) -> dict:
    """The physics check of one cell: {'active': bool, 'why': [...]} and its figures."""
    from scenarios.protocols.impedance import impedance
    from testbed import run

    why, figures = [], {}
    for th0, thd0 in PHYS_STATES:
        tr = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), PHYS_RING_S, theta_init=th0, theta_dot_init=thd0)
        kept, last, before = _kept_up(tr.theta_dot, tr.t, tr.t[-1], 1.0, 3.0)
        figures[f"ring {th0:+.1f},{thd0:+.0f}"] = [last, before]
        if kept:  # undecided at 8 s: a slow decay and a kept-up motion look alike there; follow it on
            tr = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), PHYS_RING_LONG_S, theta_init=th0,
                     theta_dot_init=thd0)
            kept, last, before = _kept_up(tr.theta_dot, tr.t, tr.t[-1], 1.0, 3.0)
            figures[f"ring {th0:+.1f},{thd0:+.0f} at {PHYS_RING_LONG_S:g} s"] = [last, before]
        if kept:
            why.append(f"ring-down from ({th0}, {thd0}) still moving at {tr.t[-1]:.0f} s: RMS {last:.3f} rad/s "
                       f"({before:.3f} 3 s before)")
    wall, n_leg = _wall_cycles(rig)
    tr = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), len(wall.theta) * rig.dt, wall=wall)
    E = _port_energy(tr, rig.dt)
    for c in range(3):
        a, b = c * n_leg, min((c + 1) * n_leg, len(E) - 1)
        e_cycle = float(E[b] - E[a])
        kept, tail, before = _kept_up(tr.theta_dot, tr.t, tr.t[b], 0.5, 2.0)
        figures[f"cycle {c} energy J"] = e_cycle
        if e_cycle < -PHYS_TOL:
            why.append(f"wall cycle {c} returned {-e_cycle:.4f} J")
        if kept:  # undecided 4 s after the release: the same cycles, this release followed on alone
            w_long, _ = _wall_cycles(rig, c + 1, last_after=PHYS_RING_LONG_S)
            tl = run(rig, impedance(rig, K_imp, B_imp, 0.0, make()), len(w_long.theta) * rig.dt, wall=w_long)
            kept, tail, before = _kept_up(tl.theta_dot, tl.t, tl.t[-1], 1.0, 3.0)
            figures[f"cycle {c} release at {PHYS_RING_LONG_S:g} s"] = [tail, before]
        if kept:
            why.append(f"wall cycle {c}: still moving {PHYS_RING_LONG_S:g} s after the release, RMS {tail:.3f} rad/s "
                       f"({before:.3f} 3 s before)")
    for A, speed in PROBES:
        _probe_cycles(rig, make, K_imp, B_imp, A, speed, why, figures)
    return dict(active=bool(why), why=why, figures=figures)


def project_verdict(rig, make, K_imp, B_imp) -> dict:
    """The project's verdict on a lean protocol (the checks of ``sea run passivity``)."""
    from scenarios.protocols.passivity import (RING_DOWN_STATES, TOL, simulate_passivity, release_decays, ring_down,
                                               verdict, wall_schedule)
    from scenarios.protocols.passivity import probe_runs
    from testbed import random_strikes

    gains = dict(K_imp=K_imp, B_imp=B_imp)
    strikes = [simulate_passivity(rig, make(), 10.6, strikes=random_strikes(10.6, np.random.default_rng(k), n=8), seed=k,
                             **gains) for k in range(2)]
    wall = wall_schedule(rig)
    w = simulate_passivity(rig, make(), len(wall.theta) * rig.dt, wall=wall, **gains)
    rings = [ring_down(rig, make(), *s, **gains) for s in RING_DOWN_STATES]
    probes = probe_runs(rig, make, tol=TOL, **gains)
    out = verdict(strikes, w, rings, TOL, release_decays(rig, w), probes)
    out["saturated_steps"] = sum(r.saturated for r in strikes) + w.saturated
    out["worst_wall_DI"] = w.energy.interval.max_violation
    return out


def factories(rig, models: dict | None) -> dict:
    """Feedforward label -> factory, the grid's five and the delayed field."""
    from controllers import CoulombOvercompensation, NoFeedforward, ViscousOvercompensation
    from scenarios.protocols.impedance import DESIGN_MGR, with_tank, make_feedforward_for

    out = {"none": NoFeedforward,
           "coulomb-overcomp 0.2": lambda: CoulombOvercompensation(DESIGN_MGR, 0.2),
           "viscous-overcomp 0.2": lambda: ViscousOvercompensation(0.2),
           "delayed field -2 theta, 50 ms": lambda: delayed_field(rig.dt)}
    if models is not None:
        out["gp"] = lambda: make_feedforward_for("gp", models)
        out["gp-sgn+tank"] = lambda: with_tank(make_feedforward_for("gp-sgn", models), rig)
    return out


def cell(rig, make, K_imp, B_imp) -> dict:
    phys, ver = physics(rig, make, K_imp, B_imp), project_verdict(rig, make, K_imp, B_imp)
    return dict(physics_active=phys["active"], verdict_active=not ver["passive"], physics=phys, verdict=ver)


# ------------------------------------------------------------------------- the tests
#: The subset run here: (feedforward, K_imp, B_imp), cells of every kind where the
#: full grid (benchmarks/eval_passivity_grid.py) found the verdict and the physics check
#: agreeing: active by both through the torque loop's negative damping (none 5 / 0),
#: saturated (none 8.5 / 0.3), a load driven into its joint limit (coulomb 0 / 0.1: only
#: the slow probe sees it), net damping kept (viscous 8.5 / 0.3), the guard's slow
#: ring-down at B_imp 0 (gp-sgn+tank 1 / 0) and its glide after a release (0 / 0.1), the
#: delayed field with its delay line booked (0 / 0.1); and the cells that decide the
#: rule "interval checks begin at rest" (docs/passivity.md, "Closed cycles from rest"):
#: passive only through the plant's own losses, which the verdict called active while
#: its intervals could begin at speed (none 3.5 / 0: the torque loop's lag a negative
#: damper of 0.027 N m s/rad against the load's 0.01; the delayed field 3.5 / 0.1, the
#: delay line's price 0.1 against the 0.083 the loop and load deliver), and the planted
#: active case that rule must not hide, the delayed field 5 / 0.1, active through
#: negative damping below the load's mode (ONLY_PROBES).
SUBSET = [
    ("none", 5.0, 0.0), ("none", 8.5, 0.3), ("coulomb-overcomp 0.2", 0.0, 0.1), ("viscous-overcomp 0.2", 8.5, 0.3),
    ("gp-sgn+tank", 1.0, 0.0), ("gp-sgn+tank", 0.0, 0.1),
    ("delayed field -2 theta, 50 ms", 0.0, 0.1),
    ("none", 3.5, 0.0), ("delayed field -2 theta, 50 ms", 3.5, 0.1), ("delayed field -2 theta, 50 ms", 5.0, 0.1),
]
#: Cells that only the verdict's closed probe cycles find active: every run that begins
#: at rest without a probe passes them.
ONLY_PROBES = [("delayed field -2 theta, 50 ms", 5.0, 0.1)]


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
    from scenarios.protocols.passivity import (RING_DOWN_STATES, simulate_passivity, release_decays, ring_down,
                                               wall_schedule)

    rings = [ring_down(rig, ExcitedAfterWall(), *s)[1] for s in RING_DOWN_STATES]
    assert all(v.passive for v in rings)  # it never wakes in a free ring-down
    wall = wall_schedule(rig)
    rel = release_decays(rig, simulate_passivity(rig, ExcitedAfterWall(), len(wall.theta) * rig.dt, wall=wall))
    assert len(rel) == 2 and not any(r["decayed"] for r in rel), rel
    rel = release_decays(rig, simulate_passivity(rig, NoFeedforward(), len(wall.theta) * rig.dt, wall=wall))
    assert len(rel) == 2 and all(r["decayed"] for r in rel), rel


@pytest.mark.parametrize("name, K_imp, B_imp", SUBSET)
def test_verdict_agrees_with_physics(rig, models, name, K_imp, B_imp):
    make = factories(rig, models)[name]
    c = cell(rig, make, K_imp, B_imp)
    assert c["verdict_active"] == c["physics_active"], (
        f"{name} K_imp {K_imp} B_imp {B_imp}: verdict {'active' if c['verdict_active'] else 'passive'} "
        f"({c['verdict']['decided_by']}), physics {'active' if c['physics_active'] else 'passive'} "
        f"({c['physics']['why']})")
    if (name, K_imp, B_imp) in ONLY_PROBES:  # the rest rule alone would have hidden it
        assert c["verdict_active"] and all(k.startswith("probe cycles") for k in c["verdict"]["decided_by"]), c["verdict"]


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
