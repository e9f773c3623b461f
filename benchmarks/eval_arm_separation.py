"""Perturbation separation on the two-joint arm, one label per sample (issue 21 item 3d).

Run on demand: ``.venv/bin/python benchmarks/eval_arm_separation.py [--seeds 4200-4219]``; the
variants of docs/arm.md section 10 with ``--seeds 0-29 --allow-tuning-seeds --disturbance ar-edges
[--ar-reach 3] [--ar-steps 0.3 1.0] [--threshold 0.3]``.

For each seed, ``scenarios.protocols.arm_identify.run_identify_arm`` with tip pushes (``DURATION``, 49.5 s,
990 samples at 20 Hz; ``--duration`` another, pushes 0.3-2.5 N in random directions) gives the data; fitted on it:
``learning.VectorSeparation`` (the defaults) and ``learning.VectorOracle`` (the same model
told the true nominal set).  Printed per seed and as means: kept (unperturbed samples
labelled nominal) and caught (perturbed samples flagged), the fit's seconds.  The
defaults were tuned on seeds ``scenarios.protocols.tuning.ARM_SEPARATION_SEEDS`` (0-4; 5-29 looked at later); the default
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
#: held back for the next change of the defaults (not run yet; apart from the tuning seeds 0-29)
NEXT_EVALUATION_SEEDS = tuple(range(4300, 4320))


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
    from scenarios.protocols.arm_identify import DURATION, ArmIdentifyConfig, run_identify_arm, separation_rates
    from scenarios.protocols.tuning import ARM_SEPARATION_SEEDS

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=_seeds, default=EVALUATION_SEEDS, help="e.g. 4200-4219 (default)")
    p.add_argument("--allow-tuning-seeds", action="store_true")
    p.add_argument("--disturbance", default="white", help="white (default), ar or ar-edges (docs/arm.md section 10)")
    p.add_argument("--ar-reach", type=int, default=None, help="ar-edges: samples beyond the white flags (default: any)")
    p.add_argument("--ar-steps", type=float, nargs=2, default=None, help="the walk's two step sizes over Sigma_d's spread")
    p.add_argument("--ar-coef", type=float, default=None)
    p.add_argument("--window", type=int, default=None)
    p.add_argument("--threshold", type=float, default=0.5, help="P(perturbed) above which a sample is flagged")
    p.add_argument("--duration", type=float, default=DURATION, help=f"identification s (default {DURATION})")
    args = p.parse_args(argv)
    kw = {k: v for k, v in dict(disturbance=args.disturbance, ar_reach=args.ar_reach, ar_steps=args.ar_steps,
                                ar_coef=args.ar_coef, window=args.window).items() if v is not None}
    tuned = sorted(set(args.seeds) & set(ARM_SEPARATION_SEEDS))
    if tuned and not args.allow_tuning_seeds:
        p.error(f"seeds {tuned} are tuning seeds (scenarios.protocols.tuning.ARM_SEPARATION_SEEDS); pass --allow-tuning-seeds")
    rows = []
    print("seed  SEM kept caught   oracle kept caught   fit s")
    with threadpool_limits(1):
        for seed in args.seeds:
            s = run_identify_arm(ArmIdentifyConfig(seed=seed, duration=args.duration)).samples
            X, truth = joint_features(s.theta, s.theta_dot, s.theta_ddot), s.label
            t0 = time.perf_counter()
            sem = VectorSeparation(**kw).fit(X, s.tau)
            t = time.perf_counter() - t0
            oracle = VectorOracle(**kw).fit(X, s.tau, truth)
            rates = [separation_rates(e.membership_ > args.threshold, truth) for e in (sem, oracle)]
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
