"""`make mutants`: cosmic-ray over the safety- and learning-critical modules (docs/testing.md).

Each module's mutants run only the tests of that module (``MODULE_TESTS``; a module not
listed runs its package's test folder), in a throw-away copy of the tree under
``results/mutants/work`` (a mutant is written to disk while its tests run: the working tree is
never touched), one mutant at a time, ``-x`` so that a killed mutant stops at the first
failing test.  Survivors are printed and written to ``results/mutants/report.md`` as
``file:line:col operator (function)``, with the score per module and per package.

    python tools/mutants.py [MODULE.py ...] [--minutes 60] [--timeout 60] [--recheck]

``--recheck`` runs only the last run's survivors again (the tests only grew, so a killed
mutant stays killed): the score after new tests, at the cost of the survivors alone.

Not part of CI (slow: 3-6 s per mutant on the shared 2-core machine).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "mutants"  # results/ is git-ignored
WORK = OUT / "work"

#: The tests of each critical module (the unit tests that exercise it, and its *_mutants file).
MODULE_TESTS = {
    "controllers/guard.py": ["tests/controllers/test_interval.py", "tests/controllers/test_guard_mutants.py"],
    "controllers/passivity.py": ["tests/controllers/test_passivity.py", "tests/controllers/test_passivity_mutants.py"],
    "controllers/momentum.py": ["tests/controllers/test_momentum.py", "tests/controllers/test_momentum_mutants.py"],
    "learning/potential.py": ["tests/controllers/test_potential.py", "tests/controllers/test_potential_mutants.py"],
    "testbed/torque_loop.py": ["tests/testbed/test_torque_loop.py", "tests/testbed/test_torque_loop_mutants.py"],
    "testbed/sensors.py": ["tests/testbed/test_physics.py", "tests/testbed/test_control_rate.py",
                           "tests/testbed/test_sensors_mutants.py"],
    "testbed/identification.py": ["tests/testbed/test_identification.py",
                                  "tests/testbed/test_identification_mutants.py"],
    "learning/sem.py": ["tests/learning/test_sem.py", "tests/learning/test_sem_mutants.py"],
    "learning/gp.py": ["tests/learning/test_gp.py"],
    "scenarios/outdir.py": ["tests/scenarios/test_out_dirs.py", "tests/scenarios/test_overwrite_safety.py",
                            "tests/scenarios/test_outdir_mutants.py"],
    "scenarios/provenance.py": ["tests/scenarios/test_overwrite_safety.py"],
}
#: The order `make mutants` runs them in when no module is named.
CRITICAL = ["controllers/guard.py", "controllers/passivity.py", "controllers/momentum.py", "learning/potential.py",
            "testbed/torque_loop.py", "testbed/sensors.py", "testbed/identification.py", "scenarios/outdir.py",
            "scenarios/provenance.py", "learning/sem.py", "learning/gp.py"]

#: Operators left out (regexes on cosmic-ray's operator names): of the binary and comparison
#: replacements only the plausible slips are kept (+/-, * and /, a boundary < vs <=, == vs !=,
#: is vs is not, in vs not in); bit operators and the random variable replacers are dropped.
EXCLUDE_OPERATORS = [
    r"core/ReplaceBinaryOperator_(?!(Add_Sub|Sub_Add|Mul_Div|Div_Mul|Pow_Mul)$)",
    r"core/ReplaceComparisonOperator_(?!(Lt_LtE|LtE_Lt|Gt_GtE|GtE_Gt|Eq_NotEq|NotEq_Eq|Is_IsNot|IsNot_Is"
    r"|In_NotIn|NotIn_In)$)",
    r"core/ReplaceUnaryOperator_(?!(USub_UAdd|Delete_USub|Delete_Not)$)",
    r"core/Variable(Replacer|Inserter)",
]


def tests_of(module: str) -> list[str]:
    tests = MODULE_TESTS.get(module) or [f"tests/{module.split('/')[0]}"]
    return [t for t in tests if (ROOT / t).exists()]


def fresh_copy() -> None:
    """The tree as it is now (uncommitted tests included) without .git, .venv, results."""
    shutil.rmtree(WORK, ignore_errors=True)
    shutil.copytree(ROOT, WORK, ignore=shutil.ignore_patterns(".git", ".venv", "results", "build",
                                                              "*.egg-info", "__pycache__", ".pytest_cache"))


def config(module: str, timeout: float) -> Path:
    tests = " ".join(tests_of(module))
    exclude = ", ".join(json.dumps(e) for e in EXCLUDE_OPERATORS)
    path = OUT / (module.replace("/", "_").removesuffix(".py") + ".toml")
    path.write_text(f"""[cosmic-ray]
module-path = "{module}"
timeout = {timeout}
excluded-modules = []
test-command = "{sys.executable} -m pytest -x -q -p no:cacheprovider {tests}"

[cosmic-ray.distributor]
name = "local"

[cosmic-ray.filters.operators-filter]
exclude-operators = [{exclude}]
""")
    return path


def _cr(*args: str, deadline: float | None = None) -> int:
    env = dict(os.environ, PYTHONPATH=str(WORK), MUJOCO_GL="egl")
    exe = Path(sys.executable).parent
    p = subprocess.Popen([str(exe / args[0]), *args[1:]], cwd=WORK, env=env, start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        return p.wait(timeout=None if deadline is None else max(1.0, deadline - time.time()))
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, 15)
        p.wait()
        return -15


def results(db: Path) -> list[tuple[dict, dict | None]]:
    dump = subprocess.run([str(Path(sys.executable).parent / "cosmic-ray"), "dump", str(db)], cwd=WORK,
                          capture_output=True, text=True, check=True).stdout
    return [tuple(json.loads(line)) for line in dump.splitlines() if line.strip()]


def summarise(module: str, rows) -> tuple[Counter, list[str]]:
    count, survivors = Counter(), []
    for item, res in rows:
        m = item["mutations"][0]
        if res is None:
            count["pending"] += 1
        elif res["worker_outcome"] == "skipped":
            count["filtered"] += 1
        elif res["worker_outcome"] != "normal":
            count["killed"] += 1  # a crash or a timeout is noticed
        elif res["test_outcome"] == "survived":
            count["survived"] += 1
            survivors.append(f"{module}:{m['start_pos'][0]}:{m['start_pos'][1]} {m['operator_name']} "
                             f"({m.get('definition_name') or '-'})")
        else:
            count["killed"] += 1
    return count, sorted(survivors, key=lambda s: int(s.split(":")[1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", help=f"paths of modules to mutate (default: {' '.join(CRITICAL)})")
    ap.add_argument("--minutes", type=float, default=60.0, help="wall-time budget of the whole run")
    ap.add_argument("--timeout", type=float, default=60.0, help="s a mutant's tests may take (then it is killed)")
    ap.add_argument("--recheck", action="store_true",
                    help="run only the survivors of the last run again (after new tests: killed ones stay killed)")
    args = ap.parse_args(argv)
    modules = args.modules or CRITICAL
    bad = [m for m in modules if not (ROOT / m).is_file()]
    if bad:
        ap.error(f"no such module: {', '.join(bad)} (give paths such as controllers/guard.py)")
    OUT.mkdir(parents=True, exist_ok=True)
    fresh_copy()
    deadline = time.time() + 60.0 * args.minutes
    lines, stopped = [], None
    for module in modules:
        cfg, db = config(module, args.timeout), OUT / (module.replace("/", "_").removesuffix(".py") + ".sqlite")
        if time.time() >= deadline:
            stopped = stopped or module
            break
        t0 = time.time()
        if args.recheck and db.is_file():
            with sqlite3.connect(db) as con:
                con.execute("DELETE FROM work_results WHERE test_outcome = 'SURVIVED'")
        else:
            db.unlink(missing_ok=True)
            _cr("cosmic-ray", "init", str(cfg), str(db))
            _cr("cr-filter-operators", str(db), str(cfg))
        if _cr("cosmic-ray", "baseline", str(cfg)) != 0:
            lines.append(f"## {module}: its tests fail without a mutant ({' '.join(tests_of(module))}); skipped")
            continue
        if _cr("cosmic-ray", "exec", str(cfg), str(db), deadline=deadline) == -15:
            stopped = module
            fresh_copy()  # a mutant may be left on disk in the copy
        count, survivors = summarise(module, results(db))
        done = count["killed"] + count["survived"]
        score = f"{100.0 * count['killed'] / done:.1f} %" if done else "-"
        block = [f"## {module}: {count['killed']} of {done} killed ({score}); {count['pending']} not run, "
                 f"{count['filtered']} filtered out; {time.time() - t0:.0f} s", *(f"- {s}" for s in survivors)]
        print(*block, sep="\n", flush=True)
        lines += block
        if stopped:
            break
    if stopped:
        lines.append(f"(the {args.minutes:g} min budget ran out at {stopped}; modules after it not run)")
    (OUT / "report.md").write_text("# Survivors by file:line (tools/mutants.py)\n\n" + "\n".join(lines) + "\n")
    print(f"report: {OUT / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
