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
7600-7609.  Evaluation: 7700-7709 (the default).  An independent plant simulator
(issue 18, item 1) was not in main when this was written: not evaluated on it.
Usage: python benchmarks/eval_modes.py [first_seed] [count] [--clean]
"""
import sys
import time

import numpy as np

from learning import classify_modes
from scenarios.identify import IdentifyConfig, run_identify
from scenarios.tuning import MODE_SEEDS

TUNING_SEEDS = MODE_SEEDS
EVALUATION_FIRST = 7700


def _row(ds, res, seconds: float) -> dict:
    row = dict(K=res.n_modes, added=res.perturbed is not None, accuracy=res.accuracy, seconds=seconds)
    lab = ds.label
    if res.perturbed is not None and lab is not None:
        row.update(caught=float(np.mean(res.perturbed[lab == 1] == 1)) if np.any(lab == 1) else float("nan"),
                   kept=float(np.mean(res.perturbed[lab == 0] == 0)))
    elif lab is not None:  # no perturbed state: nothing caught, everything kept
        row.update(caught=0.0 if np.any(lab == 1) else float("nan"), kept=1.0)
    return row


def one(seed: int, perturb: bool) -> dict:
    ds = run_identify(IdentifyConfig(seed=seed, duration=50.0, passes=6, perturb=perturb,
                                     payloads=(0.0, 0.3, 0.6))).dataset
    out = dict(seed=seed, pushes=perturb)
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


def main(first: int = EVALUATION_FIRST, count: int = 10, clean: bool = False) -> None:
    t0 = time.perf_counter()
    seeds = range(first, first + count)
    tuned = sorted(set(seeds) & set(TUNING_SEEDS))
    if tuned:
        print(f"note: seeds {tuned} are tuning seeds; the numbers on them are not an evaluation")
    for perturb in (True, False) if clean else (True,):
        rows = []
        for s in seeds:
            rows.append(one(s, perturb))
            print(f"seed {s} pushes {'on ' if perturb else 'off'}: auto: {_fmt(rows[-1]['auto'])}"
                  + (f" | --modes 3 --perturbed: {_fmt(rows[-1]['k3'])}" if perturb else ""), flush=True)
        print(_summary(rows, "auto", f"pushes {'on' if perturb else 'off'}, --modes auto"), flush=True)
        if perturb:
            print(_summary(rows, "k3", "pushes on, --modes 3 --perturbed"), flush=True)
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    flags = [a for a in sys.argv[1:] if a.startswith("--")]
    main(*(int(a) for a in sys.argv[1:3] if not a.startswith("--")), clean="--clean" in flags)
