"""The learned models of the two-joint arm on its own identification data (issue 21, items 3b-3c).

Run on demand: ``.venv/bin/python benchmarks/eval_arm_models.py [--seeds 11,12,13] [--duration 16.5]``.

For each seed, ``scenarios.protocols.arm_identify.run_identify_arm`` without pushes (the quasi-static
PD path of two incommensurate sines per joint, 20 Hz, 330 samples at 16.5 s) gives the
training set, and the next seed's run the held-out set.  Fitted on the same samples:

* ``GradientFieldGP`` on (q, tau): the position-only potential;
* ``learning.PerJointGP``, one GaussianProcess per joint on q: the per-joint baseline of a
  position-only feedforward;
* ``VectorInverseDynamics`` on (q, q_dot, tau): the potential plus per-joint residuals.

Printed per seed: the work of each position-only feedforward around three circles in
configuration space (J), the held-out RMS torque error per joint (N m), the fit times.
Nothing here was tuned on these seeds (the models' defaults were set on the planted
plants of tests/learning and on the 330-pose benchmark path, docs/arm.md section 6).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_gradient_field import CIRCLES, loop_work  # noqa: E402


def main() -> None:
    from threadpoolctl import threadpool_limits

    from learning import GradientFieldGP, PerJointGP, VectorInverseDynamics
    from scenarios.protocols.arm_identify import ArmIdentifyConfig, run_identify_arm

    args = sys.argv[1:]
    seeds = [int(s) for s in args[args.index("--seeds") + 1].split(",")] if "--seeds" in args else [11, 13, 15]
    duration = float(args[args.index("--duration") + 1]) if "--duration" in args else 16.5
    print(f"arm identification without pushes, {duration} s at 20 Hz; held out: the next seed's run")
    with threadpool_limits(1):
        for seed in seeds:
            train = run_identify_arm(ArmIdentifyConfig(seed=seed, perturb=False, duration=duration)).samples
            test = run_identify_arm(ArmIdentifyConfig(seed=seed + 1, perturb=False, duration=duration)).samples
            q, qd, tau = train.theta, train.theta_dot, train.tau
            t0 = time.perf_counter()
            field = GradientFieldGP().fit(q, tau)
            t_field = time.perf_counter() - t0
            t0 = time.perf_counter()
            per_joint = PerJointGP().fit(q, tau)
            t_joint = time.perf_counter() - t0
            t0 = time.perf_counter()
            vid = VectorInverseDynamics().fit(q, qd, tau)
            t_vid = time.perf_counter() - t0

            print(f"seed {seed} (n = {len(q)}), held out {seed + 1}; fits {t_field:.2f} / {t_joint:.2f} / {t_vid:.2f} s")
            rows = (("gradient field", field.gradient, field.gradient(test.theta)),
                    ("one GP per joint on q", per_joint.gradient, per_joint.predict(test.theta)),
                    ("VectorInverseDynamics", vid.position_part, vid.predict(test.theta, test.theta_dot)))
            for name, position, pred in rows:
                works = ", ".join(f"{loop_work(position, c, r):+.1e}" for c, r in CIRCLES)
                rms = np.sqrt(np.mean((test.tau - pred) ** 2, axis=0))
                print(f"  {name:<24} loop work {works} J; held-out RMS {', '.join(f'{x:.4f}' for x in rms)} N m")
    print(f"machine load average (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
