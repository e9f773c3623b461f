"""Where each default was tuned: the identification seeds, plants and gains, in one place.

A figure counts where it was not tuned, so every evaluation draws its seeds outside these
sets, and a test checks that the evaluation sets named in code never meet them
(``tests/scenarios/test_families.py``).  The measurements behind each choice are in
docs/learning.md, docs/sweeps.md, docs/modes.md and docs/passivity.md.
"""
from __future__ import annotations

from .impedance import B_IMP, K_IMP

__all__ = ["CLASSIFIER_SEEDS", "HARD_REGIME_SEEDS", "FAMILY_SEEDS", "MODE_SEEDS", "ARM_SEPARATION_SEEDS", "ARM_PASSIVITY_SEEDS",
           "TUNING_SEEDS",
           "PASSIVITY_GAINS", "describe"]

#: The classifier's defaults in the reference regime (identify's defaults); also identify's three passes (learn7).
CLASSIFIER_SEEDS = tuple(range(0, 8)) + tuple(range(20, 60))
#: The hard-regime options (docs/sweeps.md, "The hard regime").
HARD_REGIME_SEEDS = tuple(range(700, 720)) + tuple(range(900, 920))
#: The plant families' tuning box (scenarios.protocols.families.TUNING_BOX: the rig only). The chain choice, and
#: (issue 18, branch learn3) the SEM's final posterior (``posterior="final"``) and its label-threshold
#: candidates 0.5 / 0.7 / 0.9 (learning.sem.threshold) were judged on families tune-rig and tune-rig-2x
#: at these seeds, sampler seed 0, and nothing else (docs/learning.md "The membership and the label threshold");
#: so were the AR(1) push variants of branch learn5 (``disturbance="ar"`` etc., not taken: docs/learning.md
#: "A time-correlated push in the two-state chain"), the pass-swap diagnosis of branch learn6 (no default
#: changed: docs/learning.md "The post-release false alarms are a pass swap"), and (branch learn7) identify's
#: protocol: ``scenarios.identify.PASSES`` 3 at the 8.25 s period (``DEFAULT_DURATION`` 24.75 s), against 2 at
#: 16.5 s and 3 at 16.5 s, judged here and on CLASSIFIER_SEEDS (docs/learning.md "The default protocol: three passes").
FAMILY_SEEDS = tuple(range(2000, 2020))
#: The payload modes' defaults, with pushes and without (docs/learning.md, "K modes on the rig").
MODE_SEEDS = tuple(range(200, 213)) + tuple(range(7600, 7610))
#: The arm's separation defaults (``learning.sem.vector_separation``: the per-joint standstill rule,
#: window 10, the rigid-body start, pi 0.95, its band 2.0), on ``scenarios.protocols.arm_identify`` seeds (docs/arm.md section 10):
#: 0-4 tuned, 5-14 looked at after the 4200-4219 evaluation, and 0-29 judged the time-correlated
#: disturbance's variants and the window (branch armsep; no default changed).
ARM_SEPARATION_SEEDS = tuple(range(0, 30))
#: The arm's passivity protocol (``scenarios.protocols.arm_passivity``: CURL_K, the strikes, the wall's
#: start and the ring-downs) was set on sensor and identification seed 0 (docs/arm.md section 12);
#: so was the vector tank's smooth scale and its horizon (branch armtank; seed 1 held out).
ARM_PASSIVITY_SEEDS = (0,)
#: Every actuator identification seed (``scenarios.identify``) any default was tuned on; the arm's
#: seeds (``ARM_SEPARATION_SEEDS``) seed another protocol and are checked against the arm's evaluations.
TUNING_SEEDS = tuple(sorted(set(CLASSIFIER_SEEDS + HARD_REGIME_SEEDS + FAMILY_SEEDS + MODE_SEEDS)))
#: (K_imp N m/rad, B_imp N m s/rad) at which the passivity verdict's thresholds were first set;
#: the envelope grid (docs/passivity.md, "The envelope") is judged at every other gain too.
PASSIVITY_GAINS = (K_IMP, B_IMP)


def describe(seeds) -> str:
    """'0-7, 20-59': a seed set as ranges, for messages and reports."""
    seeds = sorted(seeds)
    out, run = [], [seeds[0]]
    for s in seeds[1:]:
        if s == run[-1] + 1:
            run.append(s)
        else:
            out.append(run)
            run = [s]
    out.append(run)
    return ", ".join(f"{r[0]}-{r[-1]}" if len(r) > 1 else str(r[0]) for r in out)
