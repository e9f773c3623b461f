"""Closed-loop step rate of the full rig loop against a bare mj_step loop (issue: testbed).

Run on demand: ``.venv/bin/python benchmarks/bench_rig.py``.  Both loops run on the
same model in the same process, interleaved, several times; medians and their ratio
are printed (this machine is shared and noisy, so only the ratio is meaningful).
The rig loop is sensors + load friction + SEA torque loop + a PD controller + hand
perturbation + logging, i.e. exactly what every scenario runs.
"""
from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from controllers import PDPositionController
from testbed import ExplorationReference, HandPerturbation, Rig, run

STEPS = 10_000
REPEATS = 7


def bare_rate(rig: Rig) -> float:
    m, d = rig.model, rig.data
    rig.reset(0.3)
    t0 = time.perf_counter()
    for _ in range(STEPS):
        mujoco.mj_step(m, d)
    return STEPS / (time.perf_counter() - t0)


def rig_rate(rig: Rig) -> float:
    ref = ExplorationReference(1.3, 8.0)
    pd = PDPositionController(20.0, 0.5, ref, ref.velocity)
    hand = HandPerturbation.random(STEPS * rig.dt, np.random.default_rng(0))
    t0 = time.perf_counter()
    run(rig, pd, STEPS * rig.dt, hand=hand)
    return STEPS / (time.perf_counter() - t0)


def main() -> None:
    rig = Rig()
    bare, full = [], []
    for _ in range(REPEATS):
        bare.append(bare_rate(rig))
        full.append(rig_rate(rig))
    b, f = statistics.median(bare), statistics.median(full)
    print(f"{'loop':<34}{'median steps/s':>16}{'x real time (1 kHz)':>22}")
    print(f"{'bare mj_step':<34}{b:>16,.0f}{b / 1000:>22.1f}")
    print(f"{'rig loop (sensors+friction+SEA+PD)':<34}{f:>16,.0f}{f / 1000:>22.1f}")
    print(f"ratio rig / bare = {f / b:.2f}   (target >= 0.50; {REPEATS} interleaved repeats of {STEPS} steps)")


if __name__ == "__main__":
    main()
