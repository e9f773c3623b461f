"""The learner on the plant families of issue 18 (scenarios/families.py), one table per family.

Run on demand: ``.venv/bin/python benchmarks/eval_families.py [SWEEP_OUT_DIR] [--set KEY=V ...]``.
Runs ``examples/sweep-families.toml`` (the evaluation families on the evaluation seeds,
SEM, oracle and momentum-gp; ``--set select=auto`` e.g. for the SEM's options chosen from
the data) through the sweep engine into SWEEP_OUT_DIR (default results/sweep-families;
finished tasks are reused from its journal) and prints per family and method the mean
kept, caught and caught at 95 % kept, its worst seed, and the SEM's ratio to the oracle
on the same datasets; then the family mean and the worst family against issue 18's
targets (caught at 95 % kept >= 0.90 mean, >= 0.80 worst family, >= 0.95 x oracle).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from scenarios.sweep_engines import run_local
from scenarios.sweeps import (PARAMETERS, append_journal, code_version, expand, load_spec, parse_spec,
                              read_journal)

ROOT = Path(__file__).resolve().parent.parent


def _spec(overrides: dict):
    raw = load_spec(ROOT / "examples" / "sweep-families.toml")
    raw.setdefault("fixed", {}).update(overrides)
    return parse_spec(raw)


def _tables(tasks, rows) -> None:
    by = {}
    for t in tasks:
        r = rows.get(t.key)
        if r is not None and r["status"] == "ok":
            by.setdefault(t.params["family"], {}).setdefault(t.method, {})[t.seed] = r
    fam_c95, fam_ratio = [], []
    for fam, methods in by.items():
        print(f"\n{fam}  ({len(next(iter(methods.values())))} seeds)")
        print(f"{'method':>12} {'kept':>7} {'caught':>7} {'c@95%kept':>10} {'worst':>7}")
        for m, rs in methods.items():
            v = np.array([[r["kept"], r["caught"], r["caught_at_95_kept"]] for r in rs.values()], float)
            print(f"{m:>12} {v[:, 0].mean():7.3f} {v[:, 1].mean():7.3f} {v[:, 2].mean():10.3f} {v[:, 2].min():7.3f}")
        if "sem" in methods and "oracle" in methods:
            seeds = sorted(set(methods["sem"]) & set(methods["oracle"]))
            s = np.mean([methods["sem"][k]["caught_at_95_kept"] for k in seeds])
            o = np.mean([methods["oracle"][k]["caught_at_95_kept"] for k in seeds])
            fam_c95.append(s)
            fam_ratio.append(s / o)
            print(f"{'sem/oracle':>12} {s / o:26.3f}")
    if fam_c95:
        print(f"\nfamily mean caught at 95 % kept {np.mean(fam_c95):.3f} (target >= 0.90), worst family "
              f"{np.min(fam_c95):.3f} (>= 0.80), worst SEM/oracle {np.min(fam_ratio):.3f} (>= 0.95)")


def main() -> None:
    args = sys.argv[1:]
    out = Path(args[0]) if args and not args[0].startswith("--") else ROOT / "results" / "sweep-families"
    overrides = {}
    for i, a in enumerate(args):
        if a == "--set":
            k, _, v = args[i + 1].partition("=")
            overrides[k] = type(PARAMETERS[k][1])(v) if not isinstance(PARAMETERS[k][1], str) else v
    tasks = expand(_spec(overrides), code_version())
    out.mkdir(parents=True, exist_ok=True)
    journal = out / "journal.jsonl"
    rows = read_journal(journal)
    todo = [t for t in tasks if t.key not in rows]

    def on_row(task, row):
        rows[task.key] = row
        append_journal(journal, row)
    if todo:
        print(f"{len(todo)} of {len(tasks)} tasks to run", flush=True)
        run_local(todo, 2, on_row)
    _tables(tasks, rows)


if __name__ == "__main__":
    main()
