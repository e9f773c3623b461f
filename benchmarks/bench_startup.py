"""How fast `sea` answers without running anything (docs/cli.md section 5, "Fast answers").

Times, as fresh processes, `sea --help`, `sea run identify --help` and the rejections of
bad input: a bad flag value, a missing dataset file, a non-empty out dir, and the six
cases of issue 17 item 11 (`stiffness --b-imp -5`, `export` of a zero-byte file, a bad
modes index, `import` with a missing column, `sweep` with an unknown key), each the
median of RUNS runs.  Ratios are against `sea --help` measured in the same run (the
interpreter's own start-up, `python -c pass`, is printed beside it).  The promise is
< 0.5 s for every rejection; the script exits 1 past it.

    python benchmarks/bench_startup.py [RUNS]
"""
from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[1]
LIMIT_S = 0.5
BASELINE = "sea --help"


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


def _inputs(tmp: Path) -> None:
    """The bad inputs of the cases: a non-empty out dir, a zero-byte model file, a modes index
    with non-numbers, a CSV without the mapped torque column, a sweep spec with an unknown key."""
    (tmp / "full").mkdir()
    (tmp / "full" / "summary.json").write_text("{}")
    (tmp / "empty.npz").write_bytes(b"")
    (tmp / "modes.json").write_text(json.dumps(dict(
        format="sea-testbed mode index", version=1, n_modes=3, feature_set="augmented",
        models=[f"model_mode{k}.npz" for k in range(3)], gravity_gains_Nm=["a", "b", "c"],
        payload_masses_kg=[0.0, 0.3, 0.6])))
    (tmp / "log.csv").write_text("time,pos\n" + "".join(f"{k / 1000!r},0.0\n" for k in range(100)))
    (tmp / "spec.toml").write_text('methods = ["sem"]\nseeds = [500]\n\n[fixed]\nbogus_key = 3\n')


def _machine() -> str:
    model = "unknown CPU"
    try:
        model = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                     if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (f"{os.cpu_count()} cores ({model}), load average {load}, {platform.system()} {platform.release()}, "
            f"Python {sys.version.split()[0]}")


def main(runs: int = 5) -> int:
    sea = ["-m", "scenarios.cli"]
    rejections = {
        "sea run identify --duration -3": ([*sea, "run", "identify", "--duration", "-3", "--out", "o"], 2),
        "sea run classify --dataset missing.npz": ([*sea, "run", "classify", "--dataset", "missing.npz",
                                                    "--out", "o"], 2),
        "sea run identify --out NON-EMPTY": ([*sea, "run", "identify", "--out", "full"], 2),
        "sea run stiffness --b-imp -5": ([*sea, "run", "stiffness", "--b-imp", "-5", "--out", "o"], 2),
        "sea export ZERO-BYTE.npz": ([*sea, "export", "empty.npz", "--out", "o"], 2),
        "sea run payload-switch --modes-index BAD": ([*sea, "run", "payload-switch", "--modes-index", "modes.json",
                                                      "--out", "o"], 2),
        "sea import (a missing column)": ([*sea, "import", "log.csv", "--map", "t=time,theta=pos,tau=torque",
                                           "--out", "o"], 2),
        "sea sweep (an unknown key)": ([*sea, "sweep", "spec.toml", "--out", "o"], 2),
    }
    cases = {"python -c pass": (["-c", "pass"], 0), BASELINE: ([*sea, "--help"], 0),
             "sea run identify --help": ([*sea, "run", "identify", "--help"], 0), **rejections}
    with tempfile.TemporaryDirectory() as tmp:
        _inputs(Path(tmp))
        res = {name: _time(argv, tmp, runs, expect) for name, (argv, expect) in cases.items()}
    base = res[BASELINE]
    print(f"median of {runs} runs; {_machine()}")
    print(f"{'command':44s} {'s':>7s} {'x ' + BASELINE:>12s}")
    for name, t in res.items():
        print(f"{name:44s} {t:7.3f} {t / base:12.2f}")
    slow = [n for n in rejections if res[n] > LIMIT_S]
    if slow:
        print(f"rejections slower than {LIMIT_S} s: {', '.join(slow)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5))
