"""Speed of the learning package (run on demand: .venv/bin/python benchmarks/bench_learning.py).

On synthetic rig-like data (tests/learning/conftest.py generator, augmented
features):

* median wall time of the full multimodal fit (DisturbanceSEM, default settings)
  at n = 330, 1000 and 3000, next to one scikit-learn GaussianProcessRegressor fit
  with its optimizer on the same data, both with one BLAS thread (the SEM's
  setting; sklearn with its default threads too at n <= 1000), ratio printed;
* a whole ``sea run classify`` on a 150 s identification run (n = 3000): wall time
  and peak resident memory of the child process;
* single-point prediction latency of GaussianProcess.predict_one (median of many
  calls, microseconds) next to scikit-learn's predict on one point.

Targets: the SEM fit no slower than the sklearn fit at every n (and under 2 s at
n = 330); the whole classify at n = 3000 under 60 s and 600 MB; predict_one under
10 us at n = 330 (issue 8).
"""
from __future__ import annotations

import os
import statistics
import sys
import time
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sklearn.exceptions import ConvergenceWarning  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402
from sklearn.gaussian_process import GaussianProcessRegressor  # noqa: E402
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel  # noqa: E402

from learning import FEATURE_SETS, DisturbanceSEM, confusion, make_features  # noqa: E402
from tests.learning.conftest import make_two_mode_dataset  # noqa: E402

FIT_TARGET_S = 2.0
PREDICT_TARGET_US = 10.0
WHOLE_TARGET_S, WHOLE_TARGET_MB = 60.0, 600.0
#: (n, repeats); the sklearn fit at n = 3000 alone takes about 10 min on 2 cores.
SIZES = ((330, 3), (1000, 1), (3000, 1))


def _median_time(fn, repeats):
    ts = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def _sklearn_fit(X, y):
    Xs = (X - X.mean(0)) / np.where(X.std(0) > 0, X.std(0), 1.0)
    kernel = ConstantKernel() * RBF(np.ones(X.shape[1])) + WhiteKernel(0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return GaussianProcessRegressor(kernel, normalize_y=True).fit(Xs, y), Xs


def _per_call_us(fn, x, n_calls=20000, batch=500):
    fn(x)
    per = []
    for _ in range(n_calls // batch):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn(x)
        per.append((time.perf_counter() - t0) / batch * 1e6)
    return statistics.median(per)


#: Runs the CLI and prints the process's own peak resident memory (kB) on exit, VmHWM
#: of /proc/self/status (per address space, so new at exec): ru_maxrss is not, Linux
#: carries it over execve, and a child forked from this process (1.5 GB after the
#: sklearn fit at n = 3000) reported that.
_CHILD = ("import sys\nfrom scenarios.cli import main\nrc = main(sys.argv[1:])\n"
          "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1]\n"
          "print('maxrss_kb', hwm)\nsys.exit(rc)")


def _whole_classify(tmp: str) -> tuple[float, float, int]:
    """``sea run classify`` on a 150 s identification run (n = 3000) in a child
    process: wall time (s), peak resident memory (MB) and n."""
    import subprocess

    env = dict(os.environ, PYTHONPATH=ROOT)
    subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "identify", "--seed", "7", "--duration", "150",
                    "--passes", "18", "--out", f"{tmp}/identify"], check=True, env=env, capture_output=True)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _CHILD, "run", "classify", "--dataset", f"{tmp}/identify/dataset.npz",
                          "--out", f"{tmp}/classify"], check=True, env=env, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t0
    peak_kb = int(out.rsplit("maxrss_kb", 1)[1].split()[0])
    n = int(np.load(f"{tmp}/identify/dataset.npz", allow_pickle=False)["t"].shape[0])
    return wall, peak_kb / 1024.0, n


def main() -> int:
    import tempfile

    rows = []
    sem330 = None
    for n, repeats in SIZES:
        ds = make_two_mode_dataset(seed=0, n=n, n_periods=n / 360.0)
        X = make_features(ds, "augmented")
        y = ds.tau
        t_sem, sem = _median_time(
            lambda: DisturbanceSEM(feature_names=FEATURE_SETS["augmented"]).fit(X, y), repeats)
        with threadpool_limits(1):  # like for like: the SEM runs with one BLAS thread
            t_sk, _ = _median_time(lambda: _sklearn_fit(X, y), repeats)
        t_sk_threads = _median_time(lambda: _sklearn_fit(X, y), repeats)[0] if n <= 1000 else float("nan")
        c = confusion(sem.labels_, ds.label)
        rows.append((n, t_sem, t_sk, t_sk_threads, c))
        print(f"n = {n}: SEM {t_sem:.2f} s, sklearn {t_sk:.2f} s (1 thread), {t_sk_threads:.2f} s "
              f"(default threads)", flush=True)
        if n == 330:
            sem330, X330 = sem, X
    with tempfile.TemporaryDirectory() as tmp:
        whole = _whole_classify(tmp)

    gp = sem330.gp_
    Xn = gp.X_train_  # the moving nominal samples (standstill is not trained on)
    sk_model, _ = _sklearn_fit(Xn, gp.y_train_)
    x = X330[7].copy()
    xs = ((x - Xn.mean(0)) / np.where(Xn.std(0) > 0, Xn.std(0), 1.0))[None, :]
    us_one = _per_call_us(gp.predict_one, x)
    gp_all = sem330.initial_gp_  # GP on all 330 samples
    us_all = _per_call_us(gp_all.predict_one, x)
    us_sk = _per_call_us(lambda z: sk_model.predict(z), xs, n_calls=4000, batch=200)
    assert abs(gp.predict_one(x) - gp.predict(x[None, :])[0]) < 1e-9

    print(f"\nlearning benchmark (synthetic two-mode data, augmented features; {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f})")
    print(f"{'quantity':44s} {'ours':>10s} {'sklearn':>10s} {'ratio':>8s} {'target':>10s}")
    for n, t_sem, t_sk, t_skt, c in rows:
        ok = "  ok" if t_sem <= t_sk and (n != 330 or t_sem < FIT_TARGET_S) else "  MISSED"
        print(f"{'full multimodal fit, n=%d (s)' % n:44s} {t_sem:10.2f} {t_sk:10.2f} "
              f"{t_sem / t_sk:8.2f} {'<= 1':>10s}{ok}")
        if t_skt == t_skt:
            print(f"{'   sklearn with its default threads (s)':44s} {'':10s} {t_skt:10.2f} {t_sem / t_skt:8.2f}")
        print(f"{'   kept / caught on this data':44s} {c.unperturbed_kept_rate:10.3f} "
              f"{c.perturbed_caught_rate:10.3f}")
    wall, peak, n = whole
    print(f"{'whole sea run classify, n=%d: wall (s)' % n:44s} {wall:10.1f} {'':10s} {'':8s} "
          f"{'< 60 s':>10s}{'  ok' if wall < WHOLE_TARGET_S else '  MISSED'}")
    print(f"{'   peak resident memory (MB)':44s} {peak:10.0f} {'':10s} {'':8s} "
          f"{'< 600 MB':>10s}{'  ok' if peak < WHOLE_TARGET_MB else '  MISSED'}")
    ok = "  ok" if us_one < PREDICT_TARGET_US else "  MISSED"
    print(f"{'single-point predict, n=%d (us)' % gp.X_train_.shape[0]:44s} {us_one:10.2f} "
          f"{us_sk:10.1f} {us_one / us_sk:8.3f} {'< 10 us':>10s}{ok}")
    ok = "  ok" if us_all < PREDICT_TARGET_US else "  MISSED"
    print(f"{'single-point predict, n=%d (us)' % gp_all.X_train_.shape[0]:44s} {us_all:10.2f} "
          f"{'':>10s} {'':>8s} {'< 10 us':>10s}{ok}")
    print("(sklearn column: one GaussianProcessRegressor fit with its optimizer on all "
          "samples / GaussianProcessRegressor.predict on one point; SEM fit uses "
          "blas_threads=1)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
