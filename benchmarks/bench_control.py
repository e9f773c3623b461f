"""Impedance control with the GP feedforward: step rate, feedforward and guard cost, reproduce time.

Run on demand: ``.venv/bin/python benchmarks/bench_control.py [--no-reproduce]``.
In one process, interleaved: a bare mj_step loop, the rig loop under the impedance
controller with no feedforward, and with the position-only GP feedforward fitted on
a 330-sample identification dataset; the sgn feedforward with and without the
energy-tank guard (``controllers.guard``, target: the guard adds < 2 us per step), with the
exact-sensor credit the scenarios run and with the robust credit of the stated sensor bound;
the feedforward's own cost per call; and the wall time of ``sea reproduce --quick``
in a subprocess.  Medians and ratios (shared, noisy machine).
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco

from controllers import (BIAS, GAIN_ERROR, EnergyTank, GPFeedforward, ImpedanceController, NoFeedforward,
                         TabulatedFeedforward)
from learning import GaussianProcess, make_features
from scenarios.protocols.impedance import DESIGN_INERTIA, DESIGN_MGR, TANK_CAPACITY, TANK_EFFICIENCY
from scenarios.protocols.impedance import with_tank as scenario_tank
from scenarios.identify import IdentifyConfig, run_identify
from testbed import Rig, run

STEPS = 10_000
REPEATS = 7


def fitted_gps() -> tuple[GaussianProcess, GaussianProcess]:
    """GPs on the nominal and the augmented (sgn) state of one identification run."""
    ds = run_identify(IdentifyConfig(seed=0)).dataset
    nominal = GaussianProcess(feature_names=("theta", "theta_dot", "theta_ddot")).fit(
        make_features(ds, "nominal"), ds.tau)
    augmented = GaussianProcess(feature_names=("theta", "theta_dot", "theta_ddot", "sgn_theta_dot")).fit(
        make_features(ds, "augmented"), ds.tau)
    return nominal, augmented


def loop_rate(rig: Rig, ff) -> float:
    if callable(ff) and not hasattr(ff, "name"):
        ff = ff()  # a factory: a guard has state, so each run gets a fresh one
    ctrl = ImpedanceController(3.5, 0.1, 0.0, ff)
    t0 = time.perf_counter()
    run(rig, ctrl, STEPS * rig.dt, theta_init=0.3)
    return STEPS / (time.perf_counter() - t0)


def bare_rate(rig: Rig) -> float:
    rig.reset(0.3)
    m, d = rig.model, rig.data
    t0 = time.perf_counter()
    for _ in range(STEPS):
        mujoco.mj_step(m, d)
    return STEPS / (time.perf_counter() - t0)


def ff_cost_us(ff, n: int = 50_000) -> float:
    t0 = time.perf_counter()
    for i in range(n):
        ff(0.001 * (i % 1000) - 0.5, 0.3)
    return 1e6 * (time.perf_counter() - t0) / n


def guard_cost_us(guard, n: int = 50_000) -> float:
    """us per observe_port + call of a guard (what testbed.run does each step), alone."""
    observe = guard.observe_port
    t0 = time.perf_counter()
    for i in range(n):
        observe(0.2, 0.01, 0.2)
        guard(0.001 * (i % 1000) - 0.5, 0.3)
    return 1e6 * (time.perf_counter() - t0) / n


def _report_guard(with_sgn, with_tank, with_robust, cost_sgn, cost_tank, cost_robust) -> None:
    """The guard's cost: loops with and without it (exact-sensor and robust credit), and its call alone."""
    gs, gt = statistics.median(with_sgn), statistics.median(with_tank)
    print(f"{'rig + impedance + gp-sgn':<40}{gs:>16,.0f}{gs / 1000:>22.1f}")
    print(f"{'rig + impedance + gp-sgn+tank (guard)':<40}{gt:>16,.0f}{gt / 1000:>22.1f}")
    paired = sorted(1e6 * (1 / t_ - 1 / s_) for s_, t_ in zip(with_sgn, with_tank))  # interleaved pairs
    print(f"guard: ratio guarded / unguarded loop = {gt / gs:.2f}; added per control step "
          f"{1e6 * (1 / gt - 1 / gs):.2f} us (target < 2 us); paired repeats {paired[0]:.2f} to {paired[-1]:.2f} us")
    gr = statistics.median(with_robust)
    paired_r = sorted(1e6 * (1 / t_ - 1 / s_) for s_, t_ in zip(with_sgn, with_robust))
    print(f"{'rig + impedance + gp-sgn+tank, robust credit':<40}{gr:>16,.0f}{gr / 1000:>22.1f}")
    print(f"guard, robust credit: ratio guarded / unguarded loop = {gr / gs:.2f}; added per control step "
          f"{1e6 * (1 / gr - 1 / gs):.2f} us (target < 2 us); paired repeats {paired_r[0]:.2f} to {paired_r[-1]:.2f} us")
    cs, ct, cr = (statistics.median(x) for x in (cost_sgn, cost_tank, cost_robust))
    adds = sorted(t_ - s_ for s_, t_ in zip(cost_sgn, cost_tank))
    adds_r = sorted(t_ - s_ for s_, t_ in zip(cost_sgn, cost_robust))
    print(f"guard call alone (observe_port + call), median: {ct:.2f} us against the gp-sgn table call "
          f"{cs:.2f} us: adds {ct - cs:.2f} us (ratio {ct / cs:.2f}; paired {adds[0]:.2f} to {adds[-1]:.2f} us)")
    print(f"  robust credit: {cr:.2f} us: adds {cr - cs:.2f} us (ratio {cr / cs:.2f}; paired {adds_r[0]:.2f} to "
          f"{adds_r[-1]:.2f} us); robust / exact-sensor added cost {(cr - cs) / (ct - cs):.2f}")
    print(f"machine load average (1, 5, 15 min) at the end: {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


def main() -> None:
    gp, gp_sgn = fitted_gps()
    rig = Rig()
    exact = GPFeedforward(gp.predict_one, 3, expansion=gp.position_expansion())
    ff_gp = TabulatedFeedforward(exact)  # what the scenarios run
    v = gp_sgn.branch_speed()
    ff_sgn = TabulatedFeedforward(GPFeedforward(gp_sgn.predict_one, 4, use_sgn=True, branch_speed=v,
                                                expansion=gp_sgn.branch_average_expansion(v)))

    def tank():
        return scenario_tank(ff_sgn, rig)  # what the scenarios run (exact-sensor credit)

    def tank_robust():
        # the robust credit under the stated contact-sensor bound (EnergyTank's default)
        return EnergyTank(ff_sgn, dt=rig.dt, load_inertia=DESIGN_INERTIA, mgr=DESIGN_MGR, capacity=TANK_CAPACITY,
                          efficiency=TANK_EFFICIENCY, gain_error=GAIN_ERROR, bias=BIAS)

    bare, none, with_gp, with_exact, cost_gp, cost_exact, cost_none = [], [], [], [], [], [], []
    with_sgn, with_tank, cost_sgn, cost_tank, with_robust, cost_robust = [], [], [], [], [], []
    for _ in range(REPEATS):
        bare.append(bare_rate(rig))
        none.append(loop_rate(rig, NoFeedforward()))
        with_gp.append(loop_rate(rig, ff_gp))
        with_exact.append(loop_rate(rig, exact))
        with_sgn.append(loop_rate(rig, ff_sgn))
        with_tank.append(loop_rate(rig, tank))
        with_robust.append(loop_rate(rig, tank_robust))
        cost_gp.append(ff_cost_us(ff_gp))
        cost_exact.append(ff_cost_us(exact))
        cost_none.append(ff_cost_us(NoFeedforward()))
        cost_sgn.append(ff_cost_us(ff_sgn))
        cost_tank.append(guard_cost_us(tank()))
        cost_robust.append(guard_cost_us(tank_robust()))
    b, n0, g, ge = (statistics.median(x) for x in (bare, none, with_gp, with_exact))
    per_step_us = 1e6 * (1 / g - 1 / n0)
    print(f"GP: n = {len(gp.y_train_)} training samples, 3 features")
    print(f"{'loop':<40}{'median steps/s':>16}{'x real time (1 kHz)':>22}")
    print(f"{'bare mj_step':<40}{b:>16,.0f}{b / 1000:>22.1f}")
    print(f"{'rig + impedance, no feedforward':<40}{n0:>16,.0f}{n0 / 1000:>22.1f}")
    print(f"{'rig + impedance + GP feedforward':<40}{g:>16,.0f}{g / 1000:>22.1f}   (target >= 50x)")
    print(f"{'  ... exact kernel sum each step':<40}{ge:>16,.0f}{ge / 1000:>22.1f}")
    print(f"ratio GP loop / bare = {g / b:.2f}; GP loop / no-feedforward loop = {g / n0:.2f}")
    print(f"feedforward added per control step (loop difference): {per_step_us:.2f} us   (target < 5 us)")
    print(f"  (exact kernel sum: {1e6 * (1 / ge - 1 / n0):.2f} us; spline table error {ff_gp.max_table_error:.1e} N m)")
    _report_guard(with_sgn, with_tank, with_robust, cost_sgn, cost_tank, cost_robust)
    print(f"call alone, median: table {statistics.median(cost_gp):.2f} us, exact GPFeedforward "
          f"{statistics.median(cost_exact):.2f} us, NoFeedforward {statistics.median(cost_none):.2f} us")
    if "--no-reproduce" not in sys.argv:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "scenarios.cli", "reproduce", "--quick", "--out", tmp],
                               capture_output=True, text=True, cwd=Path(__file__).resolve().parent.parent)
            wall = time.perf_counter() - t0
            status = "ok" if r.returncode == 0 else f"FAILED: {r.stderr.strip()[-300:]}"
        print(f"sea reproduce --quick: {wall:.1f} s wall   (target < 60 s) [{status}]")


if __name__ == "__main__":
    main()
