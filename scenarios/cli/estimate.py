"""What a run will cost, before it starts: samples, memory, time (docs/cli.md section 4).

A stated linear/quadratic model with constants measured on the reference machine (2
cores, shared; Python 3.11, numpy 2, MuJoCo 4), rounded up.  A run whose estimate
passes :data:`LIMIT_TIME_S` or :func:`memory_limit` is refused before anything runs,
with the estimate and the flag that allows it (``--allow-large``).  The estimates are
for planning, not promises: a slower or busier machine takes longer.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from .common import UsageError

__all__ = ["Estimate", "LIMIT_TIME_S", "MEMORY_CAP_BYTES", "memory_limit", "identify_estimate",
           "classify_estimate", "experiment_estimate", "sweep_seconds", "sweep_estimate", "check"]

RATE_HZ = 20.0
#: s: the longest estimated run accepted without --allow-large.
LIMIT_TIME_S = 600.0
#: bytes: the most estimated memory accepted without --allow-large (or half the RAM, if less).
MEMORY_CAP_BYTES = 2 * 1024**3
MB = 1024**2

#: identify: process base (Python, MuJoCo, numpy, matplotlib, Rerun), per simulated second
#: (the 1 kHz log, the recording's buffer and its encoded copy), per simulated second of wall
#: time, fixed start-up.  Measured: 252 MB / 3.6 s at 16.5 s, 333 MB / 4.6 s at 132 s; the run
#: itself 18 ms and 0.86 MB per simulated second.
IDENTIFY_BASE_BYTES, IDENTIFY_BYTES_PER_S = 250 * MB, 1.0 * MB
IDENTIFY_FIXED_S, IDENTIFY_S_PER_S = 3.5, 0.02
#: classify (both feature sets, baselines, the held-out run) up to ``EXACT_N`` samples, where
#: every GP is exact: memory 220 MB + 150 B n^2, time 4.4e-5 s n^2 + the start-up.  Measured:
#: n = 330, 660, 1000: 3.7, 19.0, 32.6 s and 20, 61, 151 MB above the base.
CLASSIFY_BASE_BYTES, CLASSIFY_BYTES_PER_N2 = 220 * MB, 150.0
CLASSIFY_FIXED_S, CLASSIFY_S_PER_N2 = 3.5, 4.4e-5
#: Above it the SEM iterations use the projected process (learning.gp.leave_out.EXACT_MAX_SAMPLES)
#: and what grows is the five exact factorisations of the final models: + 35 B (n^2 - 1000^2)
#: and + 2.5e-10 s (n^3 - 1000^3).  Measured (CPU s, peak MB; 2-core machine, load 2-3.5):
#: n = 1000, 2000, 3000, 6000: 23, 26, 27, 60 s and 316, 362, 517-531, 1295 MB.
EXACT_N = 1000
CLASSIFY_BYTES_PER_N2_LARGE, CLASSIFY_S_PER_N3_LARGE = 35.0, 2.5e-10


@dataclass(frozen=True)
class Estimate:
    """A run's cost: 20 Hz samples, peak memory (bytes), wall time (s)."""

    what: str
    samples: int
    memory_bytes: float
    time_s: float

    def describe(self) -> str:
        samples = f"about {self.samples} samples at 20 Hz, " if self.samples else ""
        return f"{samples}{self.memory_bytes / MB:,.0f} MB of memory and {_duration(self.time_s)}"


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:,.0f} h"


def memory_limit() -> float:
    """bytes: ``MEMORY_CAP_BYTES`` or half this machine's RAM, whichever is less."""
    try:
        ram = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return float(MEMORY_CAP_BYTES)
    return float(min(MEMORY_CAP_BYTES, ram / 2))


def identify_estimate(duration_s: float) -> Estimate:
    """``sea run identify --duration S``."""
    return Estimate(f"--duration {duration_s:g} s", int(duration_s * RATE_HZ),
                    IDENTIFY_BASE_BYTES + IDENTIFY_BYTES_PER_S * duration_s,
                    IDENTIFY_FIXED_S + IDENTIFY_S_PER_S * duration_s)


def classify_estimate(n: int, what: str = "the dataset") -> Estimate:
    """``sea run classify`` on ``n`` samples."""
    small, large = float(min(n, EXACT_N)), float(max(n, EXACT_N))
    return Estimate(f"{what} ({n} samples)", int(n),
                    CLASSIFY_BASE_BYTES + CLASSIFY_BYTES_PER_N2 * small ** 2
                    + CLASSIFY_BYTES_PER_N2_LARGE * (large ** 2 - EXACT_N ** 2),
                    CLASSIFY_FIXED_S + CLASSIFY_S_PER_N2 * small ** 2
                    + CLASSIFY_S_PER_N3_LARGE * (large ** 3 - float(EXACT_N) ** 3))


#: the impedance experiments: the 1 kHz loop under impedance control, measured 12-18 ms per
#: simulated second (zero-impedance 1-2 cycles, passivity 3-24 strikes) and, every run's 1 kHz
#: trajectory (152 kB/s) kept until it is presented, 753 MB peak for passivity's 2004 s in 40 s.
EXPERIMENT_S_PER_S, EXPERIMENT_BYTES_PER_S = 0.02, 0.3 * MB


def sweep_seconds(waypoints, speed: float, ramp: float, dwell: float) -> float:
    """s simulated by ``testbed.ProbeDrive.sweep(waypoints, speed, ...)``: a dwell, then per
    leg its distance at ``speed`` plus one ramp and one dwell."""
    legs = [abs(b - a) for a, b in zip(waypoints[:-1], waypoints[1:])]
    return dwell + sum(d / speed + min(ramp, d / speed) + dwell for d in legs)


def experiment_estimate(what: str, simulated_s: float, classify_first: bool) -> Estimate:
    """An impedance experiment simulating ``simulated_s`` s in all (classify first when a
    learned model is not given as a file)."""
    c = classify_estimate(330) if classify_first else Estimate("", 0, 0.0, 0.0)
    return Estimate(what, 0, max(IDENTIFY_BASE_BYTES + EXPERIMENT_BYTES_PER_S * simulated_s, c.memory_bytes),
                    IDENTIFY_FIXED_S + EXPERIMENT_S_PER_S * simulated_s + c.time_s)


#: one sweep task (an identify without its start-up, one detection method): 0.02 s per simulated
#: second plus 6.5e-6 s n^2 (bench_sweep: 20 identify + SEM tasks at 16.5 s, n = 330, took 1.03 s
#: each serially, 0.33 s of it the simulation); a worker holds a process base and one classify.
SWEEP_TASK_S_PER_N2 = 6.5e-6


def sweep_estimate(tasks: int, duration_s: float, rate_hz: float, jobs: int) -> Estimate:
    """``sea sweep``: ``tasks`` tasks of at most ``duration_s`` s at ``rate_hz`` on ``jobs`` workers."""
    n = duration_s * rate_hz
    per_task = IDENTIFY_S_PER_S * duration_s + SWEEP_TASK_S_PER_N2 * n ** 2
    worker = max(IDENTIFY_BASE_BYTES + IDENTIFY_BYTES_PER_S * duration_s, classify_estimate(int(n)).memory_bytes)
    jobs = max(1, min(jobs, tasks))
    return Estimate(f"the sweep ({tasks:,} tasks on {jobs} worker{'s' * (jobs > 1)})", 0,
                    IDENTIFY_BASE_BYTES + jobs * worker, IDENTIFY_FIXED_S + tasks * per_task / jobs)


def check(est: Estimate, allow_large: bool) -> None:
    """Refuse an estimate past the limits unless ``allow_large``; ``UsageError`` names the flag."""
    mem_limit = memory_limit()
    over = []
    if est.time_s > LIMIT_TIME_S:
        over.append(f"{_duration(LIMIT_TIME_S)}")
    if est.memory_bytes > mem_limit:
        over.append(f"{mem_limit / MB:,.0f} MB")
    if over and not allow_large:
        raise UsageError(f"{est.what}: estimated {est.describe()} on the reference machine, past the limit of "
                         f"{' and '.join(over)} (docs/cli.md); pass --allow-large to run it anyway, or split it "
                         "into shorter runs")
