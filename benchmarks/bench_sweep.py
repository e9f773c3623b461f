"""sea sweep engines: local-pool speedup over serial, and Ray's overhead per task (issue 9).

Run on demand: ``.venv/bin/python benchmarks/bench_sweep.py [N_TASKS] [REPEATS]``
(default 20 tasks, 2 repeats).  The same N tasks (identify + the SEM, seeds 0..N-1)
run serially in this process, on the local process pool (one worker per core) and,
when Ray is installed, on a local Ray with as many CPUs, interleaved ``REPEATS``
times.  Prints the medians of the wall times, the speedup serial / local and
Ray's overhead per task (ray - local) / N with the ratio ray / local.  The tables of
all three engines are checked equal (timing aside).  Targets: speedup >= 1.7 on 2
cores (what is left is start-up: importing MuJoCo and SciPy in each worker, and the
tail where one core idles).
"""
from __future__ import annotations

import os
import statistics
import sys
import time

from scenarios.sweeps import expand, parse_spec, run_local, run_ray, run_serial


def _timed(engine, tasks) -> tuple[float, dict]:
    rows = {}

    def on_row(t, row):
        rows[t.key] = {k: v for k, v in row.items() if k != "seconds"}

    t0 = time.perf_counter()
    engine(tasks, on_row)
    return time.perf_counter() - t0, rows


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    jobs = os.cpu_count() or 1
    tasks = expand(parse_spec(dict(seeds=list(range(n)), methods=["sem"])))
    engines = {"serial": run_serial, "local": lambda ts, cb: run_local(ts, jobs, cb)}
    try:
        import ray  # noqa: F401
        engines["ray"] = lambda ts, cb: run_ray(ts, jobs, None, cb)
    except ImportError:
        print("ray not installed (pip install .[cluster]): Ray's overhead not measured")
    walls = {k: [] for k in engines}
    tables = {}
    for rep in range(repeats):
        for name, engine in engines.items():
            wall, rows = _timed(engine, tasks)
            walls[name].append(wall)
            tables.setdefault(name, rows)
            print(f"repeat {rep}: {name:>6} {wall:7.1f} s for {n} tasks", flush=True)
    assert all(t == tables["serial"] for t in tables.values()), "engines disagree"
    med = {k: statistics.median(v) for k, v in walls.items()}
    print(f"\n{n} tasks (identify + SEM), {jobs} cores, medians of {repeats} interleaved repeats; "
          f"tables equal on every engine")
    print(f"serial {med['serial']:.1f} s, local {med['local']:.1f} s: speedup serial/local = "
          f"{med['serial'] / med['local']:.2f} (target >= 1.7 on 2 cores)")
    if "ray" in med:
        print(f"ray {med['ray']:.1f} s: ray/local = {med['ray'] / med['local']:.2f}, overhead per task "
              f"(ray - local) / {n} = {(med['ray'] - med['local']) / n * 1000:.0f} ms")


if __name__ == "__main__":
    main()
