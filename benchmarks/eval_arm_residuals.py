"""Do the arm's learned velocity residuals help at the tip? (issue 21, item 3c)

Run on demand: ``.venv/bin/python benchmarks/eval_arm_residuals.py [--seeds 0,1,2]``.

For each seed: the there-and-back identification run the arm's scenarios learn from
(``scenarios.protocols.arm_rendering.identification_samples``, 33 s, 660 samples), and on it

* ``GradientFieldGP`` (q -> tau): the position-only potential ``sea run arm`` renders with;
* ``VectorInverseDynamics`` (q, q_dot -> tau): its own potential plus one GP per joint on
  (q, q_dot_joint), the residual (friction and what is no gradient).

Then zero impedance at the tip along the scenario's line (``run_arm_zero_impedance``), RMS
and peak tip force (N) per feedforward: none, the analytic gravity (exact masses), the
gradient field, VectorInverseDynamics' position part alone, the position part plus the
residual unguarded, and the residual inside ``controllers.VectorEnergyTank`` (0.05 J, as the
arm's passivity tanks), the form the project runs any velocity-dependent part in.
Seed 0 is the arm's tuning seed (scenarios.protocols.tuning); the others were not tuned on.
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def feedforwards(rig, samples):
    """name -> feedforward of the comparison (analytic, gradient field and the residual's forms)."""
    import controllers
    import learning
    from scenarios.protocols.arm_rendering import feedforwards_for, learned_potential

    out = feedforwards_for(rig, ("none", "analytic-exact"))
    out["gradient-field"] = learned_potential(samples)
    model = learning.VectorInverseDynamics().fit(samples.theta, samples.theta_dot, samples.tau)
    position = controllers.PotentialFeedforward(model)

    def residual(theta, theta_dot):
        return model.residual_torque(theta, theta_dot)[0]

    class Unguarded:
        """The position part plus the residual, no guard (for the comparison only)."""

        name, has_residual = "unguarded", True

        def __call__(self, theta, theta_dot):
            return np.asarray(position(theta, theta_dot), float) + residual(theta, theta_dot)

        def potential(self, theta):
            return position.potential(theta)

    out["potential+residual position part"] = position
    out["potential+residual, unguarded"] = Unguarded()
    out["potential+residual in the tank"] = controllers.VectorEnergyTank(position, residual, dt=rig.dt,
                                                                         capacity=0.05)
    return out


def main() -> None:
    from threadpoolctl import threadpool_limits

    import testbed
    from scenarios.protocols import arm_rendering as ar

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0,1,2", help="comma-separated identification seeds (default 0,1,2)")
    seeds = [int(s) for s in p.parse_args().seeds.split(",")]
    rig = testbed.Rig(testbed.ARM2_MODEL_PATH)
    rows = {}
    with threadpool_limits(1):
        for seed in seeds:
            t0 = time.perf_counter()
            ffs = feedforwards(rig, ar.identification_samples(seed, ar.MODEL_DURATION, rig))
            z = ar.run_arm_zero_impedance(ar.ArmZeroConfig(seed=seed, feedforwards=tuple(ffs)), None, rig, made=ffs)
            for name in ffs:
                rows.setdefault(name, []).append((z.rms_force[name], z.max_force[name]))
            print(f"seed {seed}: {time.perf_counter() - t0:.1f} s", flush=True)
    print(f"\nzero impedance at the tip, RMS (peak) force in N, seeds {','.join(map(str, seeds))}")
    for name, vals in rows.items():
        cells = "  ".join(f"{r:.3f} ({m:.2f})" for r, m in vals)
        print(f"  {name:<36}{cells}  mean RMS {np.mean([r for r, _ in vals]):.3f}")


if __name__ == "__main__":
    main()
