"""Payload modes on unseen identification seeds (issue 8's acceptance numbers).

For each seed: ``identify --payloads 0,0.3,0.6`` (50 s, hand pushes off, then on),
``classify_modes`` with K = 3 (labels only) and, pushes off, ``--modes auto``.
Prints per seed and the mean / worst: mode accuracy (best permutation), with pushes
caught / kept of the perturbed state, and the mean time of one K = 3 classify.  The
defaults were tuned on seeds 200-212; pass others.  Usage: python benchmarks/eval_modes.py [first_seed] [count]
"""
import sys
import time

import numpy as np

from learning import classify_modes
from scenarios.identify import IdentifyConfig, run_identify


def one(seed: int, perturb: bool) -> dict:
    ds = run_identify(IdentifyConfig(seed=seed, duration=50.0, passes=6, perturb=perturb,
                                     payloads=(0.0, 0.3, 0.6))).dataset
    t0 = time.perf_counter()
    res = classify_modes(ds, 3, perturbed=perturb, seed=0, fit_gps=False)
    row = dict(seed=seed, perturb=perturb, accuracy=res.accuracy, seconds=time.perf_counter() - t0)
    if perturb:
        lab = ds.label
        row.update(caught=float(np.mean(res.perturbed[lab == 1] == 1)), kept=float(np.mean(res.perturbed[lab == 0] == 0)))
    else:
        row["auto_K"] = classify_modes(ds, "auto", seed=0, fit_gps=False).n_modes
    return row


def main(first: int = 400, count: int = 10) -> None:
    t0 = time.perf_counter()
    for perturb in (False, True):
        rows = [one(s, perturb) for s in range(first, first + count)]
        for r in rows:
            print(r, flush=True)
        acc = np.array([r["accuracy"] for r in rows])
        line = f"pushes {'on ' if perturb else 'off'}: mode accuracy mean {acc.mean():.3f} worst {acc.min():.3f}"
        if perturb:
            c = np.array([r["caught"] for r in rows])
            k = np.array([r["kept"] for r in rows])
            line += f"; caught mean {c.mean():.3f} worst {c.min():.3f}; kept mean {k.mean():.3f} worst {k.min():.3f}"
        else:
            line += f"; auto picks K = 3 on {sum(r['auto_K'] == 3 for r in rows)}/{count}"
        line += f"; {np.mean([r['seconds'] for r in rows]):.1f} s per K = 3 classify"
        print(line, flush=True)
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
