"""How fast `sea` answers without running anything (docs/cli.md, "Fast answers").

Times, as fresh processes, `sea --help`, `sea run identify --help` and three
rejections (a bad flag value, a missing dataset file, a non-empty out dir), each the
median of RUNS runs, beside `python -c pass` (the interpreter's own start-up) as the
baseline: the ratio is what this project adds.  The promise is < 1 s each.

    python benchmarks/bench_startup.py [RUNS]
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[1]
LIMIT_S = 1.0


def _time(argv: list[str], cwd: str, runs: int, expect: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, *argv], cwd=cwd, env=env, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if r.returncode != expect:
            raise SystemExit(f"{' '.join(argv)}: exit {r.returncode}, expected {expect}: {r.stderr.strip()}")
    return statistics.median(times)


def main(runs: int = 7) -> int:
    sea = ["-m", "scenarios.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        full = Path(tmp) / "full"
        full.mkdir()
        (full / "summary.json").write_text("{}")
        cases = {
            "python -c pass (baseline)": (["-c", "pass"], 0),
            "sea --help": ([*sea, "--help"], 0),
            "sea run identify --help": ([*sea, "run", "identify", "--help"], 0),
            "sea run identify --duration -3": ([*sea, "run", "identify", "--duration", "-3", "--out", "o"], 2),
            "sea run classify --dataset missing.npz": ([*sea, "run", "classify", "--dataset", "missing.npz",
                                                        "--out", "o"], 2),
            "sea run identify --out NON-EMPTY": ([*sea, "run", "identify", "--out", str(full)], 2),
        }
        res = {name: _time(argv, tmp, runs, expect) for name, (argv, expect) in cases.items()}
    base = res["python -c pass (baseline)"]
    print(f"median of {runs} runs, {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"{'command':42s} {'s':>7s} {'x baseline':>10s}")
    for name, t in res.items():
        print(f"{name:42s} {t:7.3f} {t / base:10.1f}")
    slow = [n for n, t in res.items() if t > LIMIT_S]
    if slow:
        print(f"slower than {LIMIT_S} s: {', '.join(slow)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 7))
