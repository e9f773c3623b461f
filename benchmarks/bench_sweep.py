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

from scenarios.sweep.engines import run_local, run_ray, run_serial
from scenarios.sweep.tasks import expand
from scenarios.sweep.spec import parse_spec


def _timed(engine, tasks) -> tuple[float, dict, float]:
    """Wall time (s), the rows without their timing, and the sum of the tasks' own seconds."""
    rows, busy = {}, []

    def on_row(t, row):
        rows[t.key] = {k: v for k, v in row.items() if k != "seconds"}
        busy.append(row["seconds"])

    t0 = time.perf_counter()
    engine(tasks, on_row)
    return time.perf_counter() - t0, rows, sum(busy)


def _burn(_: int) -> float:
    t0 = time.perf_counter()
    s = 0
    for i in range(6_000_000):
        s += i * i
    return time.perf_counter() - t0


def ceiling(jobs: int) -> float:
    """What this machine gives right now: ``jobs`` copies of a pure-Python loop, serial
    time over the time on a pool of ``jobs`` (no data, no imports: the best any pool
    can do while other jobs share the cores)."""
    import multiprocessing as mp

    t0 = time.perf_counter()
    for i in range(jobs):
        _burn(i)
    serial = time.perf_counter() - t0
    with mp.get_context("spawn").Pool(jobs) as pool:
        pool.map(_burn, [0] * jobs)  # start-up outside the timing
        t0 = time.perf_counter()
        pool.map(_burn, range(jobs))
        return serial / (time.perf_counter() - t0)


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
    ceilings = []
    walls, busy = {k: [] for k in engines}, {k: [] for k in engines}
    tables = {}
    for rep in range(repeats):
        ceilings.append(ceiling(jobs))
        print(f"repeat {rep}: machine ceiling (pure-Python loop, {jobs} processes) {ceilings[-1]:.2f}", flush=True)
        for name, engine in engines.items():
            wall, rows, b = _timed(engine, tasks)
            walls[name].append(wall)
            busy[name].append(b)
            tables.setdefault(name, rows)
            print(f"repeat {rep}: {name:>6} {wall:7.1f} s for {n} tasks; sum of task times {b:7.1f} s "
                  f"(tasks in flight on average: {b / wall:.2f}); load average {os.getloadavg()[0]:.1f}",
                  flush=True)
    assert all(t == tables["serial"] for t in tables.values()), "engines disagree"
    med = {k: statistics.median(v) for k, v in walls.items()}
    print(f"\n{n} tasks (identify + SEM), {jobs} cores, medians of {repeats} interleaved repeats; "
          f"tables equal on every engine")
    print(f"machine ceiling now: {statistics.median(ceilings):.2f} (a pure-Python loop on {jobs} processes)")
    print("tasks in flight on average (sum of task times / wall): "
          + ", ".join(f"{k} {statistics.median(busy[k]) / med[k]:.2f}" for k in med)
          + "; a speedup below it means the tasks themselves ran slower: cores shared with other jobs")
    print(f"serial {med['serial']:.1f} s, local {med['local']:.1f} s: speedup serial/local = "
          f"{med['serial'] / med['local']:.2f} (target >= 1.7 on 2 cores; load average now {os.getloadavg()[0]:.1f})")
    if "ray" in med:
        print(f"ray {med['ray']:.1f} s: ray/local = {med['ray'] / med['local']:.2f}, overhead per task "
              f"(ray - local) / {n} = {(med['ray'] - med['local']) / n * 1000:.0f} ms")


if __name__ == "__main__":
    main()
