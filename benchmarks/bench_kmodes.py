"""Speed of the K-mode classification (run on demand: .venv/bin/python benchmarks/bench_kmodes.py [repeats]).

On the rig dataset of ``sea run identify --payloads 0,0.3,0.6 --seed 7601`` (50 s,
n = 1000, hand pushes on; issue 18's example, one of the tuning seeds 7600-7609):
median wall time over ``repeats`` (3) of ``learning.classify_modes`` with K = 3 and
the perturbed state (labels and the three per-mode GPs: ``classify --modes 3
--perturbed``), of its labels alone (``fit_gps=False``), of ``--modes auto
--perturbed`` (once: four candidates), and of one scikit-learn GaussianProcessRegressor fit with its
optimizer on all 1000 samples (the baseline, measured in the same run; ratio
printed).  BLAS is held to one thread for all of them (``sem.blas_limit``; on the
shared 2-core machine several threads per process thrash: one mode GP fit took 45 s
with the default threads under load, 2.2 s with one).  Target (issue 18): K = 3 with
pushes at n = 1000 in < 20 s (127 s before).
"""
from __future__ import annotations

import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench_learning import _sklearn_fit  # noqa: E402

from learning import classify_modes, make_features
from learning.sem import engine as sem  # noqa: E402
from scenarios.identify import IdentifyConfig, run_identify  # noqa: E402

SEED = 7601


def _median(fn, repeats: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def main(repeats: int = 3) -> None:
    ds = run_identify(IdentifyConfig(seed=SEED, duration=50.0, passes=6, perturb=True,
                                     payloads=(0.0, 0.3, 0.6))).dataset
    X = make_features(ds, "augmented")
    rows = [("classify --modes 3 --perturbed (labels + 3 GPs)",
             lambda: classify_modes(ds, 3, perturbed=True, seed=SEED), repeats),
            ("  its labels only", lambda: classify_modes(ds, 3, perturbed=True, seed=SEED, fit_gps=False), repeats),
            ("classify --modes auto --perturbed (once)",
             lambda: classify_modes(ds, "auto", perturbed=True, seed=SEED), 1)]
    measured = [(name, *_median(fn, r)) for name, fn, r in rows]
    with sem.blas_limit(1):
        t_sk, sk_all = _median(lambda: _sklearn_fit(X, ds.tau), repeats)
    print(f"identify --payloads 0,0.3,0.6 --seed {SEED} (pushes on): n = {len(ds.t)}; machine: "
          f"{os.cpu_count()} cores (shared); median of {repeats}, one BLAS thread")
    print(f"{'quantity':50s} {'median s':>9s} {'/ sklearn':>10s}  range s")
    for name, t, all_ in measured + [("one sklearn GP fit, n = 1000", t_sk, sk_all)]:
        print(f"{name:50s} {t:9.2f} {t / t_sk:10.2f}  {min(all_):.2f}-{max(all_):.2f}")
    print("target: classify --modes 3 --perturbed < 20 s")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
