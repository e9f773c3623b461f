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
import ast
import json
import os
import random
import shutil
import sqlite3
import subprocess
import sys
import time
import tomllib
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "mutants"  # results/ is git-ignored
WORK = OUT / "work"

#: The tables (tools/mutants.toml): the tests of each critical module, the modules mutated only in
#: some definitions, and the order `make mutants` runs the critical modules in.
_TABLES = tomllib.loads((ROOT / "tools" / "mutants.toml").read_text())
MODULE_TESTS: dict[str, list[str]] = _TABLES["tests"]
MODULE_FUNCTIONS: dict[str, list[str]] = _TABLES["functions"]
CRITICAL: list[str] = _TABLES["critical"]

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


def line_ranges(module: str) -> list[str] | None:
    """``"first-last"`` line ranges of the module's MODULE_FUNCTIONS definitions (None: the whole module)."""
    names = MODULE_FUNCTIONS.get(module)
    if names is None:
        return None
    tree = ast.parse((ROOT / module).read_text())
    found = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))}
    missing = [n for n in names if n not in found]
    if missing:
        raise SystemExit(f"mutants: {module} has no definition {', '.join(missing)} (update MODULE_FUNCTIONS)")
    return [f"{min([found[n].lineno, *(d.lineno for d in found[n].decorator_list)])}-{found[n].end_lineno}"
            for n in names]


def sample(db: Path, n: int, seed: int = 0) -> tuple[int, int]:
    """Keep a seeded random ``n`` of the pending mutants, mark the others skipped ("Filtered sample").

    The draw is over the mutants sorted by (line, column, operator, occurrence), so the same
    module source and seed give the same sample.  Returns (kept, pending before)."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult
    with use_db(str(db), WorkDB.Mode.open) as wdb:
        items = sorted(wdb.pending_work_items, key=lambda it: (tuple(it.mutations[0].start_pos),
                       it.mutations[0].operator_name, it.mutations[0].occurrence))
        if len(items) <= n:
            return len(items), len(items)
        keep = set(random.Random(seed).sample(range(len(items)), n))
        drop = [it.job_id for i, it in enumerate(items) if i not in keep]
        wdb.set_multiple_results(drop, WorkResult(output="Filtered sample", worker_outcome=WorkerOutcome.SKIPPED))
        return n, len(items)


def fresh_copy() -> None:
    """The tree as it is now (uncommitted tests included) without .git, .venv, results."""
    shutil.rmtree(WORK, ignore_errors=True)
    shutil.copytree(ROOT, WORK, ignore=shutil.ignore_patterns(".git", ".venv", "results", "build",
                                                              "*.egg-info", "__pycache__", ".pytest_cache"))


def config(module: str, timeout: float) -> Path:
    # the copy's tests: a test file written after the run started is not in it
    tests = " ".join(t for t in tests_of(module) if (WORK / t).exists())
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
    ranges = line_ranges(module)
    if ranges is not None:
        with path.open("a") as f:
            f.write(f"\n[cosmic-ray.filters.line-filter.lines]\n{json.dumps(module)} = {json.dumps(ranges)}\n")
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
    dump = subprocess.run([str(Path(sys.executable).parent / "cosmic-ray"), "dump", str(db)], cwd=OUT,
                          capture_output=True, text=True, check=True).stdout
    return [tuple(json.loads(line)) for line in dump.splitlines() if line.strip()]


def summarise(module: str, rows) -> tuple[Counter, list[str]]:
    count, survivors = Counter(), []
    for item, res in rows:
        m = item["mutations"][0]
        if res is None:
            count["pending"] += 1
        elif res["worker_outcome"] == "skipped":
            count["unsampled" if res.get("output") == "Filtered sample" else "filtered"] += 1
        elif res["worker_outcome"] != "normal":
            count["killed"] += 1  # a crash or a timeout is noticed
        elif res["test_outcome"] == "survived":
            count["survived"] += 1
            survivors.append(f"{module}:{m['start_pos'][0]}:{m['start_pos'][1]} {m['operator_name']} "
                             f"({m.get('definition_name') or '-'})")
        else:
            count["killed"] += 1
    return count, sorted(survivors, key=lambda s: int(s.split(":")[1]))


def block_of(module: str, count: Counter, survivors: list[str], wall: float | None = None,
             ran: int = 0) -> list[str]:
    """The report's lines of one module: killed of run, score, sample, wall time, survivors."""
    done = count["killed"] + count["survived"]
    score = f"{100.0 * count['killed'] / done:.1f} %" if done else "-"
    head = (f"## {module}: {count['killed']} of {done} killed ({score}); {count['pending']} not run, "
            f"{count['filtered']} filtered out"
            + (f", a seeded sample of {done + count['pending']} of {done + count['pending'] + count['unsampled']}"
               if count["unsampled"] else ""))
    if wall is not None:
        head += f"; {wall:.0f} s" + (f" ({wall / ran:.1f} s a mutant)" if ran > 0 else "")
    return [head, *(f"- {s}" for s in survivors)]


def report_only(modules: list[str]) -> int:
    lines = []
    for module in modules:
        db = OUT / (module.replace("/", "_").removesuffix(".py") + ".sqlite")
        if db.is_file():
            lines += block_of(module, *summarise(module, results(db)))
        else:
            lines.append(f"## {module}: not run")
    print(*lines, sep="\n")
    (OUT / "report.md").write_text("# Survivors by file:line (tools/mutants.py)\n\n" + "\n".join(lines) + "\n")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", help=f"paths of modules to mutate (default: {' '.join(CRITICAL)})")
    ap.add_argument("--minutes", type=float, default=60.0, help="wall-time budget of the whole run")
    ap.add_argument("--timeout", type=float, default=60.0, help="s a mutant's tests may take (then it is killed)")
    ap.add_argument("--sample", type=int, default=None, metavar="N",
                    help="run a seeded random N of each module's mutants (the score of a sample; default: all)")
    ap.add_argument("--seed", type=int, default=0, help="seed of --sample's draw")
    ap.add_argument("--recheck", action="store_true",
                    help="run only the survivors of the last run again (after new tests: killed ones stay killed)")
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: the report of the modules' last results (results/mutants/*.sqlite)")
    args = ap.parse_args(argv)
    modules = args.modules or CRITICAL
    bad = [m for m in modules if not (ROOT / m).is_file()]
    if bad:
        ap.error(f"no such module: {', '.join(bad)} (give paths such as controllers/guard.py)")
    OUT.mkdir(parents=True, exist_ok=True)
    if args.report_only:
        return report_only(modules)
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
            if line_ranges(module) is not None:
                _cr("cr-filter-lines", "--config", str(cfg), str(db))
            if args.sample is not None:
                sample(db, args.sample, args.seed)
        before = 0 if not db.is_file() else sum(
            1 for _, r in results(db) if r is not None and r["worker_outcome"] != "skipped")
        if _cr("cosmic-ray", "baseline", str(cfg)) != 0:
            lines.append(f"## {module}: its tests fail without a mutant ({' '.join(tests_of(module))}); skipped")
            print(lines[-1], flush=True)
            continue
        if _cr("cosmic-ray", "exec", str(cfg), str(db), deadline=deadline) == -15:
            stopped = module
            fresh_copy()  # a mutant may be left on disk in the copy
        count, survivors = summarise(module, results(db))
        done = count["killed"] + count["survived"]
        block = block_of(module, count, survivors, time.time() - t0, done - before)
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
