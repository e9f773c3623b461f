"""The reference regime (claim C1) over the issue-18 seed sets, resumable (issue 18, "no worse").

Run on demand, as one background job:
``nice -n 10 .venv/bin/python benchmarks/eval_reference.py [OUT_DIR] [--sets c1,wide] [--report]``.

The path is the one behind the README's C1 row: ``benchmarks/eval_classification.py``
(``classify(run_identify(IdentifyConfig(seed=s)).dataset, "augmented", seed=0)``) for
seeds 100-119 and 300-319, and ``examples/sweep-c1.toml`` (the sweep's ``sem`` method,
the same call: window 0.25 s = 5 samples and pi = 0.95 at 20 Hz are DisturbanceSEM's
defaults) for seeds 1000-1199.  One BLAS thread.  Each seed's dataset is cached in
OUT_DIR/datasets (``learning.save_dataset``, no pickle), its labels and P(perturbed) in
OUT_DIR/labels, and its row appended (one JSON line, flushed) to OUT_DIR/rows.jsonl:
a second run skips the seeds already there.  ``--report`` only prints.

Prints per set: kept and caught mean / 10th percentile / worst with the worst seeds, the
seeds that miss, against issue 18's targets (C1 sets: kept >= 0.99 and caught >= 0.97,
taken as the sets' means, and every seed's minimum printed; 1000-1199: the worst seed
catches >= 0.80).  The defaults were tuned on seeds 0-7, 20-59 and 700-719 (the hard
regime), never on these.
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

SETS = {"c1": tuple(range(100, 120)) + tuple(range(300, 320)), "wide": tuple(range(1000, 1200))}
TARGETS = {"c1": dict(kept_mean=0.99, caught_mean=0.97), "wide": dict(caught_min=0.80)}
DEFAULT_OUT = Path("/tmp/h-refbench-data/reference")


def _dataset(out: Path, seed: int):
    from learning import load_dataset, save_dataset
    from scenarios.identify import IdentifyConfig, run_identify

    path = out / "datasets" / f"identify-{seed}.npz"
    if path.is_file():
        return load_dataset(path)
    ds = run_identify(IdentifyConfig(seed=seed)).dataset
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    save_dataset(tmp, ds)
    os.replace(tmp, path)
    return ds


def one(out: Path, seed: int) -> dict:
    """The seed's row: kept / caught counts and rates, fitted sigma_d, seconds."""
    from learning import classify

    ds = _dataset(out, seed)
    t0 = time.perf_counter()
    res = classify(ds, "augmented", seed=0)
    secs = time.perf_counter() - t0
    c = res.confusion
    (out / "labels").mkdir(parents=True, exist_ok=True)
    np.savez(out / "labels" / f"sem-{seed}.npz", labels=res.labels, membership=res.membership)
    return dict(seed=seed, kept=c.unperturbed_kept_rate, caught=c.perturbed_caught_rate,
                unperturbed=c.unperturbed_total, kept_n=c.unperturbed_kept, perturbed=c.perturbed_total,
                caught_n=c.perturbed_total - c.perturbed_kept, sigma_d=float(res.sem.sigma_d_),
                n=int(len(ds.t)), seconds=secs)


def _rows(path: Path) -> dict[int, dict]:
    rows = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                r = json.loads(line)
                rows[int(r["seed"])] = r
            except (json.JSONDecodeError, KeyError):
                continue  # a torn last line
    return rows


def _report(rows: dict[int, dict], sets: list[str]) -> None:
    for name in sets:
        got = [rows[s] for s in SETS[name] if s in rows]
        if not got:
            continue
        k = np.array([r["kept"] for r in got])
        c = np.array([r["caught"] for r in got])
        seeds = np.array([r["seed"] for r in got])
        wc, wk = np.argsort(c)[:3], np.argsort(k)[:3]
        print(f"\nset {name}: {len(got)} of {len(SETS[name])} seeds ({SETS[name][0]}-{SETS[name][-1]})")
        print(f"  kept   mean {k.mean():.4f}  p10 {np.percentile(k, 10):.4f}  worst {k.min():.4f} "
              f"(seeds {', '.join(f'{seeds[i]}: {k[i]:.3f}' for i in wk)})")
        print(f"  caught mean {c.mean():.4f}  p10 {np.percentile(c, 10):.4f}  worst {c.min():.4f} "
              f"(seeds {', '.join(f'{seeds[i]}: {c[i]:.3f}' for i in wc)})")
        t = TARGETS[name]
        if "kept_mean" in t:
            print(f"  target kept mean >= {t['kept_mean']}: {'met' if k.mean() >= t['kept_mean'] else 'NOT met'}; "
                  f"caught mean >= {t['caught_mean']}: {'met' if c.mean() >= t['caught_mean'] else 'NOT met'}; "
                  f"seeds under 0.99 kept: {sorted(seeds[k < 0.99].tolist())}; "
                  f"under 0.97 caught: {sorted(seeds[c < 0.97].tolist())}")
        if "caught_min" in t:
            bad = sorted(seeds[c < t["caught_min"]].tolist())
            print(f"  target worst seed caught >= {t['caught_min']}: {'met' if not bad else 'NOT met'}; "
                  f"seeds under it: {bad}")
        print(f"  median fit {np.median([r['seconds'] for r in got]):.2f} s")


def main(argv: list[str]) -> None:
    out = Path(argv[0]) if argv and not argv[0].startswith("--") else DEFAULT_OUT
    sets = ["c1", "wide"]
    if "--sets" in argv:
        sets = argv[argv.index("--sets") + 1].split(",")
        unknown = [s for s in sets if s not in SETS]
        if unknown:
            raise SystemExit(f"--sets: unknown {unknown}; known: {', '.join(SETS)}")
    out.mkdir(parents=True, exist_ok=True)
    path = out / "rows.jsonl"
    rows = _rows(path)
    if "--report" not in argv:
        from threadpoolctl import threadpool_limits

        todo = [s for name in sets for s in SETS[name] if s not in rows]
        print(f"{len(todo)} seeds to run (rows in {path})", flush=True)
        with threadpool_limits(1):
            for s in todo:
                r = one(out, s)
                rows[s] = r
                with open(path, "a") as f:
                    f.write(json.dumps(r) + "\n")
                    f.flush()
                    os.fsync(f.fileno())
                print(f"seed {s}: kept {r['kept_n']}/{r['unperturbed']} caught {r['caught_n']}/{r['perturbed']} "
                      f"{r['seconds']:.1f} s", flush=True)
    _report(rows, sets)
    print(f"\nmachine: {os.cpu_count()} cores (shared), load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main(sys.argv[1:])
