"""Payload switching across seeds and masses (issue 19): is the oracle passive, is
switching+tank passive, close to the oracle and quick to switch?

For each seed and mass set: ``sea run payload-switch`` in memory (identification,
``classify --modes 3``, the zero-impedance runs).  Prints per run the RMS interaction
torque of oracle / switching / switching+tank, the verdicts with their worst
violations and the mounts' energy (booked as a port of their own), the median
detection latency and the longest deferred switch; then the worst over all runs
against the targets (oracle and switching+tank passive, switching+tank RMS <= 1.2 x
the oracle's, median latency <= 100 ms).  Seeds 0, 5 and 11 are the issue's audit
seeds (seed 0 is the scenario's default, on which the old deferral step and
ESTIMATOR_SIGMA were set; seed 5, quick, decided that switching+tank switches at
once); the others were not looked at before this evaluation.

The verdicts begin their intervals at rest (the probe's dwell at each turn), as ``sea
run passivity`` does since issue 19's third pass; ``any start`` is the every-interval
figure beside it.  The oracle the passivity claim is about is ``oracle+tank`` (the true
mode's model under the same guarantee as switching+tank); the unguarded ``oracle`` is
reported too, with no guarantee of its own (its per-mode gp-sgn residual).

Usage: python benchmarks/eval_payload_switch.py [--quick] [--seeds 0,5,11,1,2,3]
       [--masses 0,0.3,0.6 --masses 0,0.45,0.9] [--skip N]   (runs seed by seed, both mass sets)
"""
import argparse
import time

import numpy as np

from scenarios.payload_switch import JUDGED, PayloadSwitchConfig, run_payload_switch


def one(seed: int, masses: tuple, quick: bool) -> dict:
    t0 = time.perf_counter()
    r = run_payload_switch(PayloadSwitchConfig(seed=seed, quick=quick, masses=masses, feedforwards=JUDGED))
    p, det = r.passivity, r.detection
    return dict(seed=seed, masses=masses, rms={n: r.rms[n] for n in JUDGED},
                passive={n: p[n]["passive"] for n in p}, worst_J={n: p[n]["worst_violation_J"] for n in p},
                any_start_J={n: p[n]["worst_violation_any_start_J"] for n in p},
                mount_J=p["oracle"]["mount_energy_J"], latency_ms=det["detection_latency_ms"]["median"],
                longest_wrong_s=p["switching+tank"]["longest_wrong_model_s"],
                seconds=time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 sweeps per run instead of 6")
    ap.add_argument("--seeds", default="0,5,11,1,2,3")
    ap.add_argument("--masses", action="append", default=None, help="comma-separated kg, repeatable")
    ap.add_argument("--skip", type=int, default=0, help="leave out the first N runs (seed-major order)")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    sets = [tuple(float(m) for m in s.split(",")) for s in (a.masses or ["0,0.3,0.6", "0,0.45,0.9"])]
    rows = []
    for seed, masses in [(seed, masses) for seed in seeds for masses in sets][a.skip:]:
        row = one(seed, masses, a.quick)
        rows.append(row)
        ratio = row["rms"]["switching+tank"] / row["rms"]["oracle"]
        print(f"seed {seed:3d} masses {masses}: RMS oracle {row['rms']['oracle']:.4f} +tank "
              f"{row['rms']['oracle+tank']:.4f} switching {row['rms']['switching']:.4f} +tank "
              f"{row['rms']['switching+tank']:.4f} N m (x{ratio:.2f} the oracle's); "
              f"passive {row['passive']} worst {({k: round(v, 4) for k, v in row['worst_J'].items()})} J "
              f"(any start {({k: round(v, 4) for k, v in row['any_start_J'].items()})}); "
              f"mounts {row['mount_J']:+.3f} J; latency median {row['latency_ms']} ms; "
              f"longest wrong model {row['longest_wrong_s']:.2f} s ({row['seconds']:.0f} s)", flush=True)
    ratios = [r["rms"]["switching+tank"] / r["rms"]["oracle"] for r in rows]
    ratios_t = [r["rms"]["switching+tank"] / r["rms"]["oracle+tank"] for r in rows]
    lat = [r["latency_ms"] for r in rows if r["latency_ms"] is not None]
    print(f"over {len(rows)} runs: oracle passive {sum(r['passive']['oracle'] for r in rows)}/{len(rows)}, "
          f"oracle+tank passive {sum(r['passive']['oracle+tank'] for r in rows)}/{len(rows)} "
          f"(worst {max(r['worst_J']['oracle+tank'] for r in rows):.4f} J), "
          f"switching+tank passive {sum(r['passive']['switching+tank'] for r in rows)}/{len(rows)} "
          f"(worst {max(r['worst_J']['switching+tank'] for r in rows):.4f} J, oracle "
          f"{max(r['worst_J']['oracle'] for r in rows):.4f} J); switching+tank / oracle RMS worst "
          f"{max(ratios):.2f} (median {np.median(ratios):.2f}), / oracle+tank worst {max(ratios_t):.2f}; "
          f"median latency worst {max(lat):.0f} ms")


if __name__ == "__main__":
    main()
