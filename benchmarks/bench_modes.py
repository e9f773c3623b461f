"""Online mode estimation: what the estimator and the switching feedforward add per control step.

Run on demand: ``.venv/bin/python benchmarks/bench_modes.py``.  K = 3
``TabulatedFeedforward`` spline tables (gravity of the 0.73 kg link with 0 / 0.3 /
0.6 kg at 0.10 m) feed a ``ModeEstimator`` (defaults: decimation 10, i.e. a 100 Hz
filter update whose cost is spread over 10 steps) and a ``SwitchingFeedforward``.
Per control step the loop does what ``testbed.run`` does: ``observe_port`` then the
feedforward call.  Baseline in the same run, interleaved: one ``TabulatedFeedforward``
call per step.  Prints the median us per step over the repeats, the added cost and
the ratio.  Target (issue 8): the online estimator adds < 5 us per control step.
"""
from __future__ import annotations

import math
import statistics
import time

from controllers import (
    GPFeedforward,
    ModeEstimator,
    SwitchingFeedforward,
    TabulatedFeedforward,
)

STEPS = 100_000
REPEATS = 9
MGR = tuple((0.73 + m) * 9.81 * 0.10 for m in (0.0, 0.3, 0.6))  # N m


def table(mgr: float) -> TabulatedFeedforward:
    """The spline table of a position-only model mgr sin(theta) (N m), as the scenarios run it."""
    return TabulatedFeedforward(GPFeedforward(lambda x: mgr * math.sin(float(x[0])), 3))


def signals(n: int) -> list[tuple[float, float, float]]:
    """(theta rad, theta_dot rad/s, tau + tau_ext N m) of a +-1.2 rad sweep at 0.5 rad/s, mode 1."""
    out = []
    for i in range(n):
        th = 1.2 * math.sin(0.5 / 1.2 * i * 1e-3)
        out.append((th, 0.5 * math.cos(0.5 / 1.2 * i * 1e-3), MGR[1] * math.sin(th)))
    return out


def baseline_us(ff, sig) -> float:
    t0 = time.perf_counter()
    for th, om, _ in sig:
        ff(th, om)
    return 1e6 * (time.perf_counter() - t0) / len(sig)


def switching_us(sw: SwitchingFeedforward, sig) -> float:
    sw.reset()
    observe = sw.observe_port
    t0 = time.perf_counter()
    for th, om, y in sig:
        observe(y, 0.0, 0.0)
        sw(th, om)
    return 1e6 * (time.perf_counter() - t0) / len(sig)


def main() -> None:
    tables = [table(m) for m in MGR]
    sig = signals(STEPS)
    rules = {rule: SwitchingFeedforward(ModeEstimator(tables, sigma=0.08), tables, rule=rule)
             for rule in ("map", "blend")}
    base, cost = [], {rule: [] for rule in rules}
    for _ in range(REPEATS):
        base.append(baseline_us(tables[0], sig))
        for rule, sw in rules.items():
            cost[rule].append(switching_us(sw, sig))
    b = statistics.median(base)
    print(f"K = 3 tables, decimation {rules['map'].estimator.decimation} "
          f"({1e3 / rules['map'].estimator.decimation:.0f} Hz filter), {STEPS} steps x {REPEATS} repeats, median:")
    print(f"  baseline: one TabulatedFeedforward call      {b:6.3f} us/step")
    for rule, c in cost.items():
        m = statistics.median(c)
        print(f"  observe_port + SwitchingFeedforward ({rule:5s}) {m:6.3f} us/step: adds {m - b:6.3f} us "
              f"(ratio {m / b:4.2f}; target < 5 us added)")
    est = rules["map"].estimator
    print(f"  check: {est.n_updates} updates in the last repeat, final mode {est.mode} (true 1)")


if __name__ == "__main__":
    main()
