"""Perturbation separation on the two-joint arm, one label per sample (issue 21 item 3d).

Run on demand: ``.venv/bin/python benchmarks/eval_arm_separation.py [--seeds 4200-4219]``.

For each seed, ``scenarios.identify_arm.run_identify_arm`` with tip pushes (33 s, 660
samples at 20 Hz, pushes 0.3-2.5 N in random directions) gives the data; fitted on it:
``learning.VectorSeparation`` (the defaults) and ``learning.VectorOracle`` (the same model
told the true nominal set).  Printed per seed and as means: kept (unperturbed samples
labelled nominal) and caught (perturbed samples flagged), the fit's seconds.  The
defaults were tuned on seeds ``scenarios.tuning.ARM_SEPARATION_SEEDS`` (0-4; 5-14 looked at later); the default
seeds here are not among them (the script refuses a tuning seed without
``--allow-tuning-seeds``).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: the evaluation seeds of docs/arm.md section 10 (never tuned on)
EVALUATION_SEEDS = tuple(range(4200, 4220))


def _seeds(text: str) -> tuple[int, ...]:
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return tuple(out)


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    from learning import VectorOracle, VectorSeparation
    from learning.sem.vector_separation import joint_features
    from scenarios.arm import separation_rates
    from scenarios.identify_arm import ArmIdentifyConfig, run_identify_arm
    from scenarios.tuning import ARM_SEPARATION_SEEDS

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=_seeds, default=EVALUATION_SEEDS, help="e.g. 4200-4219 (default)")
    p.add_argument("--allow-tuning-seeds", action="store_true")
    args = p.parse_args(argv)
    tuned = sorted(set(args.seeds) & set(ARM_SEPARATION_SEEDS))
    if tuned and not args.allow_tuning_seeds:
        p.error(f"seeds {tuned} are tuning seeds (scenarios.tuning.ARM_SEPARATION_SEEDS); pass --allow-tuning-seeds")
    rows = []
    print("seed  SEM kept caught   oracle kept caught   fit s")
    with threadpool_limits(1):
        for seed in args.seeds:
            s = run_identify_arm(ArmIdentifyConfig(seed=seed)).samples
            X, truth = joint_features(s.theta, s.theta_dot, s.theta_ddot), s.label
            t0 = time.perf_counter()
            sem = VectorSeparation().fit(X, s.tau)
            t = time.perf_counter() - t0
            oracle = VectorOracle().fit(X, s.tau, truth)
            rates = [separation_rates(e.labels_, truth) for e in (sem, oracle)]
            row = (rates[0]["kept"], rates[0]["caught"], rates[1]["kept"], rates[1]["caught"], t)
            rows.append(row)
            print(f"{seed}  {row[0]:.3f} {row[1]:.3f}        {row[2]:.3f} {row[3]:.3f}     {row[4]:.1f}", flush=True)
    m = np.mean(rows, axis=0)
    worst = np.min(rows, axis=0)
    print(f"mean  {m[0]:.3f} {m[1]:.3f}        {m[2]:.3f} {m[3]:.3f}     {np.median([r[4] for r in rows]):.1f} (median)")
    print(f"worst {worst[0]:.3f} {worst[1]:.3f}        {worst[2]:.3f} {worst[3]:.3f}")
    print(f"targets (issue 21): kept >= 0.95 {'met' if m[0] >= 0.95 else 'NOT met'}, caught >= 0.95 "
          f"{'met' if m[1] >= 0.95 else 'NOT met'} (means over {len(rows)} seeds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
