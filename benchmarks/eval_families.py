"""The learner and every baseline on the plant families of issue 18 (scenarios/protocols/families.py), one table per family.

Run on demand: ``nice -n 10 .venv/bin/python benchmarks/eval_families.py [OUT_DIR] [--methods a,b,..]
[--set KEY=V ...] [--seeds A-B] [--any-version] [--report]``.

The tasks are ``examples/sweep-families.toml``'s points and seeds (the evaluation families
on the evaluation seeds 3100-3119, hard regime; ``--seeds 3200-3219`` the second set,
``scenarios.protocols.families.EVALUATION_SEEDS_2``) with ``--methods`` (default: every method
of ``scenarios.sweep.spec.METHODS``: the SEM, the oracle and the baselines), and
``--set sem.select=auto`` e.g. for the SEM's options chosen from the data.  Each
identification run is simulated once and every method still missing for it is run on
it, one BLAS thread, as the sweep's ``run_task`` does (the same row, the same resume
key); rows go to OUT_DIR/journal.jsonl (default results/sweep-families) as they finish,
so the run can be stopped and resumed, and ``--methods sem`` alone re-runs the SEM
column after a change of its defaults.  A row whose code version differs from the
current one is not reused; with ``--any-version`` the tables take the latest row of
each (family, method, seed) whatever its version (the baselines' rows do not depend on
the SEM's defaults: every method but ``sem`` and ``momentum-gp``, whose model is the
SEM's GP).

Prints, per family, a markdown table: each method's kept, caught (its own labels) and
caught at 95 % kept (c95, from its score) mean, its worst seed, and c95 / oracle's c95
on the same datasets; then the family mean and the worst family against issue 18's
targets (c95 >= 0.90 mean, >= 0.80 worst family, SEM >= 0.95 x oracle).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from scenarios.sweep.detection import METHODS
from scenarios.sweep.spec import PARAMETERS, load_spec, parse_spec
from scenarios.sweep.journal import append_journal, read_journal
from scenarios.sweep.tasks import code_version, expand

ROOT = Path(__file__).resolve().parent.parent
#: Methods whose result does not depend on the SEM's defaults.
SEM_FREE = tuple(m for m in METHODS if m not in ("sem", "momentum-gp"))


def _spec(overrides: dict, methods: list[str], seeds: tuple[int, int] | None = None):
    raw = load_spec(ROOT / "examples" / "sweep-families.toml")
    raw.setdefault("fixed", {}).update(overrides)
    raw["methods"] = list(methods)
    if seeds is not None:  # --seeds A-B: e.g. the second evaluation set, scenarios.protocols.families.EVALUATION_SEEDS_2
        raw["seeds"] = {"first": seeds[0], "count": seeds[1] - seeds[0] + 1}
    return parse_spec(raw)


def _seed_range(text: str) -> tuple[int, int]:
    a, sep, b = text.partition("-")
    try:
        lo, hi = int(a), int(b if sep else a)
    except ValueError:
        raise SystemExit(f"--seeds: expected A-B (e.g. 3200-3219), got {text!r}") from None
    if hi < lo:
        raise SystemExit(f"--seeds: {text!r} ends before it starts; write A-B with A <= B")
    return lo, hi


def _row(task, ident) -> dict:
    """The sweep's result row of ``task`` on the identification run ``ident`` (scenarios.sweep.tasks.task_row)."""
    from scenarios.sweep.tasks import task_row

    row = task_row(task.key, task.method, task.params, ident)
    row.update(family=task.params["task.family"], seed=task.seed, method=task.method)
    return row


def run_grouped(todo, journal: Path, rows: dict) -> None:
    """Every task of ``todo``, one identification run per (point, seed), rows appended as they finish."""
    from threadpoolctl import threadpool_limits

    from scenarios.identify import run_identify
    from scenarios.sweep.tasks import _identify_config

    groups: dict = {}
    for t in todo:
        groups.setdefault((json.dumps(t.params, sort_keys=True), t.seed), []).append(t)
    with threadpool_limits(1):
        for i, ((_, seed), tasks) in enumerate(groups.items()):
            t0 = time.perf_counter()
            ident = run_identify(_identify_config(tasks[0].params, seed))
            sim = time.perf_counter() - t0
            for t in tasks:
                r = _row(t, ident)
                rows[t.key] = r
                append_journal(journal, r)
            print(f"[{i + 1}/{len(groups)}] {tasks[0].params['task.family']} seed {seed}: identify {sim:.1f} s, "
                  + ", ".join(f"{t.method} {rows[t.key]['caught_at_95_kept'] if rows[t.key]['status'] == 'ok' else 'ERR'}"
                              for t in tasks), flush=True)


def _collect(tasks, rows: dict, any_version: bool) -> dict:
    """family -> method -> seed -> row (current version's rows; with any_version the latest of any)."""
    by: dict = {}
    if any_version:
        for r in rows.values():
            if r.get("status") == "ok" and "family" in r:
                by.setdefault(r["family"], {}).setdefault(r["method"], {})[r["seed"]] = r
    for t in tasks:
        r = rows.get(t.key)
        if r is not None and r["status"] == "ok":
            by.setdefault(t.params["task.family"], {}).setdefault(t.method, {})[t.seed] = r
    return by


def _tables(by: dict) -> None:
    fam_c95, fam_ratio = [], []
    for fam, methods in by.items():
        n = max(len(v) for v in methods.values())
        print(f"\n**{fam}** ({n} seeds)\n")
        print("| method | kept | caught | c95 mean | c95 worst (seed) | c95 / oracle |")
        print("|---|---|---|---|---|---|")
        orc = methods.get("oracle", {})
        for m in [m for m in METHODS if m in methods]:
            rs = methods[m]
            seeds = sorted(rs)
            v = np.array([[np.nan if rs[s][k] is None else rs[s][k] for k in ("kept", "caught", "caught_at_95_kept")]
                          for s in seeds], float)
            w = int(np.nanargmin(v[:, 2]))
            common = [s for s in seeds if s in orc]
            ratio = (np.nanmean([rs[s]["caught_at_95_kept"] for s in common])
                     / np.nanmean([orc[s]["caught_at_95_kept"] for s in common])) if common else float("nan")
            name = m if len(seeds) == n else f"{m} ({len(seeds)} seeds)"
            print(f"| {name} | {np.nanmean(v[:, 0]):.3f} | {np.nanmean(v[:, 1]):.3f} | {np.nanmean(v[:, 2]):.3f} | "
                  f"{v[w, 2]:.3f} ({seeds[w]}) | {ratio:.3f} |")
            if m == "sem" and common:
                fam_c95.append(np.nanmean(v[:, 2]))
                fam_ratio.append(ratio)
    if fam_c95:
        print(f"\nSEM: family mean c95 {np.mean(fam_c95):.3f} (target >= 0.90), worst family {np.min(fam_c95):.3f} "
              f"(>= 0.80), worst SEM / oracle {np.min(fam_ratio):.3f} (>= 0.95)")


def main() -> None:
    args = sys.argv[1:]
    out = Path(args[0]) if args and not args[0].startswith("--") else ROOT / "results" / "sweep-families"
    overrides, methods, seeds = {}, list(METHODS), None
    for i, a in enumerate(args):
        if a == "--seeds":
            seeds = _seed_range(args[i + 1])
        if a == "--set":
            k, _, v = args[i + 1].partition("=")
            overrides[k] = type(PARAMETERS[k][1])(v) if not isinstance(PARAMETERS[k][1], str) else v
        if a == "--methods":
            methods = args[i + 1].split(",")
            bad = [m for m in methods if m not in METHODS]
            if bad:
                raise SystemExit(f"--methods: unknown {bad}; known: {', '.join(METHODS)}")
    tasks = expand(_spec(overrides, methods, seeds), code_version())
    out.mkdir(parents=True, exist_ok=True)
    journal = out / "journal.jsonl"
    rows = read_journal(journal)
    todo = [t for t in tasks if t.key not in rows]
    if todo and "--report" not in args:
        print(f"{len(todo)} of {len(tasks)} tasks to run (code {code_version()})", flush=True)
        run_grouped(todo, journal, rows)
    _tables(_collect(tasks, rows, "--any-version" in args))


if __name__ == "__main__":
    main()
