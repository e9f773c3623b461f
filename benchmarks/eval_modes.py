"""Payload modes on unseen identification seeds (issue 8's and issue 18's acceptance numbers).

For each seed: ``identify --payloads 0,0.3,0.6`` (50 s) with hand pushes on, then
``classify_modes`` as the CLI runs it with no choice given: ``--modes auto`` with the
perturbed state left to the evidence (``perturbed="auto"``), labels only; and, for
comparison, ``--modes 3 --perturbed``.  With ``--clean`` also the same seeds with the
pushes off (``--modes auto``, perturbed left to the evidence: it must not be added).
Prints per seed and the mean / worst: the K picked, whether the perturbed state was
added, mode accuracy (best permutation), perturbed samples caught / kept, seconds.

Tuning seeds (named once here and in docs/learning.md, "K modes on the rig"): the
modes' defaults 200-212 (issue 8); issue 18's selection, evidence test and speed-ups
7600-7609.  Evaluation: 7700-7709 (the default).  With ``--plant ode`` the runs are
``identify --plant ode --payloads 0,0.3,0.6`` (the independent ODE plant, point masses at
0.10 m; testbed/ode_plant.py): seed 7800 was looked at while its payloads were added,
evaluation seeds 7810-7819 (``ODE_EVALUATION_FIRST``), nothing tuned on that plant.
``--rows FILE`` appends each seed's result as a JSON line.
Usage: python benchmarks/eval_modes.py [first_seed] [count] [--clean] [--plant ode] [--rows FILE]
"""
import json
import sys
import time

import numpy as np

from learning import classify_modes
from scenarios.identify import IdentifyConfig, run_identify
from scenarios.protocols.tuning import MODE_SEEDS

EVALUATION_FIRST = 7700
#: The ODE plant: 7800 was run while its payloads were written; evaluation from here.
ODE_EVALUATION_FIRST = 7810


def _row(ds, res, seconds: float) -> dict:
    row = dict(K=res.n_modes, added=res.perturbed is not None, accuracy=res.accuracy, seconds=seconds)
    lab = ds.label
    if res.perturbed is not None and lab is not None:
        row.update(caught=float(np.mean(res.perturbed[lab == 1] == 1)) if np.any(lab == 1) else float("nan"),
                   kept=float(np.mean(res.perturbed[lab == 0] == 0)))
    elif lab is not None:  # no perturbed state: nothing caught, everything kept
        row.update(caught=0.0 if np.any(lab == 1) else float("nan"), kept=1.0)
    return row


def one(seed: int, perturb: bool, plant: str = "rig") -> dict:
    ds = run_identify(IdentifyConfig(seed=seed, duration=50.0, passes=6, perturb=perturb,
                                     payloads=(0.0, 0.3, 0.6), plant=plant)).dataset
    out = dict(seed=seed, pushes=perturb, plant=plant)
    t0 = time.perf_counter()
    out["auto"] = _row(ds, classify_modes(ds, "auto", perturbed="auto", seed=seed, fit_gps=False),
                       time.perf_counter() - t0)
    if perturb:
        t0 = time.perf_counter()
        out["k3"] = _row(ds, classify_modes(ds, 3, perturbed=True, seed=seed, fit_gps=False),
                         time.perf_counter() - t0)
    return out


def _fmt(r: dict) -> str:
    return (f"K {r['K']} perturbed {'added' if r['added'] else 'not added'} acc {r['accuracy']:.3f} "
            f"caught {r.get('caught', float('nan')):.3f} kept {r.get('kept', float('nan')):.3f} {r['seconds']:.1f} s")


def _summary(rows, key: str, what: str) -> str:
    acc = np.array([r[key]["accuracy"] for r in rows])
    c = np.array([r[key].get("caught", np.nan) for r in rows])
    k = np.array([r[key].get("kept", np.nan) for r in rows])
    K3 = sum(r[key]["K"] == 3 for r in rows)
    added = sum(r[key]["added"] for r in rows)

    def stat(name, v):  # no pushes planted: nothing to catch
        return f"{name} n/a" if np.all(np.isnan(v)) else f"{name} mean {np.nanmean(v):.3f} worst {np.nanmin(v):.3f}"
    return (f"{what}: K = 3 on {K3}/{len(rows)}; perturbed added on {added}/{len(rows)}; mode accuracy mean "
            f"{acc.mean():.3f} worst {acc.min():.3f}; {stat('caught', c)}; {stat('kept', k)}; "
            f"median {np.median([r[key]['seconds'] for r in rows]):.1f} s")


def main(first: int | None = None, count: int = 10, clean: bool = False, plant: str = "rig",
         rows_file: str | None = None) -> None:
    t0 = time.perf_counter()
    first = (ODE_EVALUATION_FIRST if plant == "ode" else EVALUATION_FIRST) if first is None else first
    seeds = range(first, first + count)
    tuned = sorted(set(seeds) & set(MODE_SEEDS if plant == "rig" else (7800,)))
    if tuned:
        print(f"note: seeds {tuned} are tuning seeds; the numbers on them are not an evaluation")
    print(f"plant {plant}, seeds {first}-{first + count - 1}", flush=True)
    for perturb in (True, False) if clean else (True,):
        rows = []
        for s in seeds:
            rows.append(one(s, perturb, plant))
            if rows_file:
                with open(rows_file, "a") as f:
                    f.write(json.dumps(rows[-1]) + "\n")
            print(f"seed {s} pushes {'on ' if perturb else 'off'}: auto: {_fmt(rows[-1]['auto'])}"
                  + (f" | --modes 3 --perturbed: {_fmt(rows[-1]['k3'])}" if perturb else ""), flush=True)
        print(_summary(rows, "auto", f"pushes {'on' if perturb else 'off'}, --modes auto"), flush=True)
        if perturb:
            print(_summary(rows, "k3", "pushes on, --modes 3 --perturbed"), flush=True)
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    argv = sys.argv[1:]
    opts = {}
    for name in ("--plant", "--rows"):
        if name in argv:
            i = argv.index(name)
            opts[name] = argv[i + 1]
            del argv[i:i + 2]
    if opts.get("--plant", "rig") not in ("rig", "ode"):
        raise SystemExit("--plant: use rig or ode")
    main(*(int(a) for a in argv[:2] if not a.startswith("--")), clean="--clean" in argv,
         plant=opts.get("--plant", "rig"), rows_file=opts.get("--rows"))
