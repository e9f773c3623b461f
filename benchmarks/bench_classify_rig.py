"""The whole ``learning.classify`` against one scikit-learn GP fit on rig datasets (issue 18).

Run on demand: ``.venv/bin/python benchmarks/bench_classify_rig.py [--sizes 330,1000,3000]
[--repeats 3] [--sklearn-repeats N] [--cache DIR] [--labels-out FILE]``.

The datasets are the ones ``sea run identify`` writes (run once through the CLI and cached
in DIR, default /tmp/sea-bench-rig): n = 330 ``identify --seed 3 --duration 16.5 --passes 2`` (the issue's example, 16.5 s
at 20 Hz: the default until three passes became identify's default); n = 1000 ``identify --seed 3 --duration 50 --passes 6``; n = 3000 ``identify
--seed 7 --duration 150 --passes 18`` (bench_learning's whole-classify run).  For each n:
wall time of ``classify(ds, "augmented", seed=0)`` (what ``sea run classify`` fits for its
headline) and of one ``GaussianProcessRegressor`` fit with its optimiser on the same X and
tau (bench_learning._sklearn_fit), both with one BLAS thread (threadpoolctl), interleaved,
median and range of ``repeats`` (scikit-learn in the first ``--sklearn-repeats`` of them
only, default all); the ratio classify / sklearn is printed against the target <= 1, then
the same for the CPU time of the process (``time.process_time``: on the shared machine less
moved by other jobs than the wall time).  ``--labels-out`` saves each n's labels (npz) to
compare two code versions label for label: a speed change must leave them identical.
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_learning import _sklearn_fit  # noqa: E402

#: n -> the identify arguments that give it.
RUNS = {330: ["--seed", "3", "--duration", "16.5", "--passes", "2"], 1000: ["--seed", "3", "--duration", "50", "--passes", "6"],
        3000: ["--seed", "7", "--duration", "150", "--passes", "18"]}


def dataset(n: int, cache: Path):
    """The dataset ``sea run identify`` writes for size ``n`` (run once, then cached)."""
    from learning import load_dataset

    out = cache / f"identify-{n}"
    path = out / "dataset.npz"
    if not path.is_file():
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "identify", *RUNS[n], "--out", str(out)],
                       check=True, env=env, capture_output=True)
    return load_dataset(path)


def main(argv: list[str]) -> None:
    from threadpoolctl import threadpool_limits

    from learning import classify, make_features

    def opt(name, default):
        return argv[argv.index(name) + 1] if name in argv else default
    sizes = [int(s) for s in opt("--sizes", "330,1000,3000").split(",")]
    repeats = int(opt("--repeats", "3"))
    sk_repeats = int(opt("--sklearn-repeats", str(repeats)))  # at n = 3000 one sklearn fit takes ~9 min
    cache = Path(opt("--cache", "/tmp/sea-bench-rig"))
    labels_out = opt("--labels-out", None)
    saved = {}
    print(f"machine: {os.cpu_count()} cores (shared), load average {os.getloadavg()[0]:.1f} at start; "
          f"one BLAS thread; median of {repeats} [range]", flush=True)
    print(f"{'n':>5} {'classify s':>22} {'sklearn s':>22} {'ratio':>6}  target <= 1", flush=True)
    for n in sizes:
        ds = dataset(n, cache)
        X = make_features(ds, "augmented")
        t_c, t_s, cpu_c, cpu_s = [], [], [], []
        with threadpool_limits(1):
            for i in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                res = classify(ds, "augmented", seed=0)
                t_c.append(time.perf_counter() - t0)
                cpu_c.append(time.process_time() - c0)
                if i >= sk_repeats:
                    continue
                t0, c0 = time.perf_counter(), time.process_time()
                _sklearn_fit(X, ds.tau)
                t_s.append(time.perf_counter() - t0)
                cpu_s.append(time.process_time() - c0)
        saved[f"labels_{n}"] = res.labels
        saved[f"membership_{n}"] = res.membership
        mc, ms = statistics.median(t_c), statistics.median(t_s)
        c = res.confusion
        print(f"{len(ds.t):5d} {mc:8.2f} [{min(t_c):.2f}, {max(t_c):.2f}] {ms:8.2f} [{min(t_s):.2f}, {max(t_s):.2f}] "
              f"{mc / ms:6.2f}  {'ok' if mc <= ms else 'MISSED'}   (kept {c.unperturbed_kept}/{c.unperturbed_total}, "
              f"caught {c.perturbed_total - c.perturbed_kept}/{c.perturbed_total}; load {os.getloadavg()[0]:.1f})",
              flush=True)
        cc, cs = statistics.median(cpu_c), statistics.median(cpu_s)  # CPU time: less moved by the other jobs
        print(f"{'':5} CPU {cc:8.2f} [{min(cpu_c):.2f}, {max(cpu_c):.2f}] {cs:8.2f} [{min(cpu_s):.2f}, {max(cpu_s):.2f}] "
              f"{cc / cs:6.2f}", flush=True)
    if labels_out:
        np.savez(labels_out, **saved)


if __name__ == "__main__":
    main(sys.argv[1:])
