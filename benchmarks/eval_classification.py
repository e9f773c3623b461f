"""Classification rates over many independent testbed datasets (claim C1).

Run on demand: ``.venv/bin/python benchmarks/eval_classification.py [N_SEEDS] [FIRST_SEED]``.
Identification seeds default to 100..119: the learner's defaults were tuned on
``scenarios.protocols.tuning.CLASSIFIER_SEEDS``, so these are datasets it never saw.  Prints each seed's confusion, then
mean, min and max of the two rates per feature set, beside the paper's 81.7 % kept
and 84.8 % caught, and the baselines on the same data.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from learning import FEATURE_SETS, ResidualThresholdBaseline, classify, confusion, make_features
from scenarios.identify import IdentifyConfig, run_identify

PAPER_KEPT, PAPER_CAUGHT = 192 / 235, 78 / 92


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    first = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    rates = {"nominal": [], "augmented": [], "residual-threshold": []}
    times = []
    print(f"{'seed':>5} {'features':>18} {'kept':>9} {'caught':>9}")
    for seed in range(first, first + n):
        ds = run_identify(IdentifyConfig(seed=seed)).dataset
        for fs in ("nominal", "augmented"):
            t0 = time.perf_counter()
            c = classify(ds, fs, seed=0).confusion
            times.append(time.perf_counter() - t0)
            rates[fs].append((c.unperturbed_kept_rate, c.perturbed_caught_rate))
            print(f"{seed:>5} {fs:>18} {c.unperturbed_kept:>4}/{c.unperturbed_total:<4} "
                  f"{c.perturbed_total - c.perturbed_kept:>4}/{c.perturbed_total:<4}", flush=True)
        X = make_features(ds, "augmented")
        b = ResidualThresholdBaseline(feature_names=FEATURE_SETS["augmented"]).fit(X, ds.tau)
        c = confusion(b.labels_, ds.label)
        rates["residual-threshold"].append((c.unperturbed_kept_rate, c.perturbed_caught_rate))
    print(f"\n{n} datasets (identify seeds {first}-{first + n - 1}), 330 samples each; "
          f"median fit time {np.median(times):.2f} s")
    print(f"{'method':>20} {'kept mean [min, max]':>26} {'caught mean [min, max]':>26}  beats paper on every seed")
    for name, r in rates.items():
        r = np.array(r)
        beats = bool(np.all((r[:, 0] > PAPER_KEPT) & (r[:, 1] > PAPER_CAUGHT)))
        print(f"{name:>20} {r[:, 0].mean():8.3f} [{r[:, 0].min():.3f}, {r[:, 0].max():.3f}]      "
              f"{r[:, 1].mean():8.3f} [{r[:, 1].min():.3f}, {r[:, 1].max():.3f}]      {beats}")
    print(f"{'paper':>20} {PAPER_KEPT:8.3f}                    {PAPER_CAUGHT:8.3f}")


if __name__ == "__main__":
    main()
