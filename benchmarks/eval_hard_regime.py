"""Where separation fails in the hard regime of issue 9: caught by push shape and size.

Run on demand: ``.venv/bin/python benchmarks/eval_hard_regime.py [N_SEEDS] [FIRST_SEED] [METHOD] [OPTIONS]``
(default 20 seeds from 600, the SEM; OPTIONS a JSON object of detection options, e.g.
``'{"mean": "rigid-body", "label_threshold": 0.75, "standstill_speed": 0.05}'``, the
explicit-mean options ``learning.separation.EXPLICIT_MEAN_OPTIONS``).  Identify runs with pushes of 0.06-0.3 N m, 40 %
of them slow ramps with a sudden release, torque noise 0.012 N m and twice the load
friction; each perturbed sample (ground truth) is attributed to the push it falls in,
and the caught rate is broken down by the push's shape and by the sample's window
mean |tau_ext|.  Prints the table docs/sweeps.md quotes.
"""
from __future__ import annotations

import json
import sys
import time

import numpy as np

from learning import auc, caught_at_kept, confusion
from scenarios.sweep.detection import detect
from scenarios.identify import IdentifyConfig, run_identify

HARD = dict(push_amplitude=(0.06, 0.3), release_share=0.4, torque_noise=0.012, friction_scale=2.0)
BINS = (0.05, 0.1, 0.15, 0.2, 0.3)


def _shapes(ident) -> np.ndarray:
    """Per 20 Hz sample: the shape of the push it lies in ('' outside every push)."""
    t = ident.dataset.t
    out = np.full(len(t), "", dtype=object)
    for e in ident.hand.episodes:
        out[(t >= e.onset) & (t <= e.onset + e.duration + 0.05)] = e.shape
    return out


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    first = int(sys.argv[2]) if len(sys.argv) > 2 else 600
    method = sys.argv[3] if len(sys.argv) > 3 else "sem"
    options = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
    by_shape, by_size, per_seed = {}, {}, []
    for seed in range(first, first + n):
        ident = run_identify(IdentifyConfig(seed=seed, **HARD))
        ds = ident.dataset
        t0 = time.perf_counter()
        det = detect(ident, method, options)
        dt = time.perf_counter() - t0
        c = confusion(det.labels, ds.label)
        per_seed.append((seed, c.unperturbed_kept_rate, c.perturbed_caught_rate, auc(det.score, ds.label),
                         caught_at_kept(det.score, ds.label, 0.95), dt))
        pert = ds.label == 1
        shape, size = _shapes(ident), np.abs(ident.samples.tau_ext_abs)
        for s in ("smooth", "ramp-release"):
            m = pert & (shape == s)
            by_shape.setdefault(s, [0, 0])
            by_shape[s][0] += int(np.sum(det.labels[m] == 1))
            by_shape[s][1] += int(m.sum())
        idx = np.digitize(size, BINS)
        for b in range(1, len(BINS) + 1):
            m = pert & (idx == b)
            by_size.setdefault(b, [0, 0])
            by_size[b][0] += int(np.sum(det.labels[m] == 1))
            by_size[b][1] += int(m.sum())
        print(f"seed {seed}: kept {c.unperturbed_kept_rate:.3f} caught {c.perturbed_caught_rate:.3f} "
              f"AUC {per_seed[-1][3]:.3f} caught at 95 % kept {per_seed[-1][4]:.3f} ({dt:.1f} s)", flush=True)
    k, cg = np.array([p[1] for p in per_seed]), np.array([p[2] for p in per_seed])
    a, c95, dts = (np.array([p[i] for p in per_seed]) for i in (3, 4, 5))
    print(f"\n{method}, hard regime, seeds {first}-{first + n - 1}: kept {k.mean():.3f} mean (worst {k.min():.3f}), "
          f"caught {cg.mean():.3f} mean (worst {cg.min():.3f}, seed {per_seed[int(np.argmin(cg))][0]}), "
          f"AUC {a.mean():.3f}, caught at 95 % kept {c95.mean():.3f}; detect {np.median(dts):.2f} s median")
    for s, (a, b) in by_shape.items():
        print(f"  perturbed samples in {s:>12} pushes: caught {a}/{b} = {a / max(b, 1):.3f}")
    for b, (a, tot) in by_size.items():  # bin b holds [BINS[b-1], BINS[b])
        hi = f"{BINS[b]:.2f}" if b < len(BINS) else "inf"
        print(f"  window mean |tau_ext| in [{BINS[b - 1]:.2f}, {hi}) N m: caught {a}/{tot} = {a / max(tot, 1):.3f}")


if __name__ == "__main__":
    main()
