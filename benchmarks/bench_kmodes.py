"""Speed of the K-mode classification (run on demand: .venv/bin/python benchmarks/bench_kmodes.py).

On one rig dataset of ``identify --payloads 0,0.3,0.6`` (50 s, n = 1000, pushes off):
median wall time over 3 repeats of ``learning.classify_modes`` with K = 3 (labels and
the three per-mode GPs), of its labels alone (``fit_gps=False``), and of one
scikit-learn GaussianProcessRegressor fit with its optimizer on all 1000 samples (the
baseline, measured in the same run; ratio printed).  Target (issue 8): K = 3 at n =
1000 in < 10 s on the 2-core machine.
"""
from __future__ import annotations

import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench_learning import _sklearn_fit  # noqa: E402

from learning import classify_modes, make_features  # noqa: E402
from scenarios.identify import IdentifyConfig, run_identify  # noqa: E402


def _median(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ds = run_identify(IdentifyConfig(seed=1, duration=50.0, passes=6, perturb=False, payloads=(0.0, 0.3, 0.6))).dataset
    X = make_features(ds, "augmented")
    t_full = _median(lambda: classify_modes(ds, 3, seed=0))
    t_labels = _median(lambda: classify_modes(ds, 3, seed=0, fit_gps=False))
    t_sk = _median(lambda: _sklearn_fit(X, ds.tau))
    print(f"n = {len(ds.t)}, K = 3, machine: {os.cpu_count()} cores")
    print(f"{'quantity':40s} {'s':>8s} {'/ sklearn':>10s}")
    print(f"{'classify_modes (labels + 3 GPs)':40s} {t_full:8.2f} {t_full / t_sk:10.2f}   target < 10 s")
    print(f"{'classify_modes labels only':40s} {t_labels:8.2f} {t_labels / t_sk:10.2f}")
    print(f"{'one sklearn GP fit, n = 1000':40s} {t_sk:8.2f} {1.0:10.2f}")


if __name__ == "__main__":
    main()
