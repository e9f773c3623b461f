"""``sea run passivity``: is each impedance controller passive? (paper Fig. 10, Sec. VI)

Impedance control (default K_imp = 3.5, B_imp = 0.1 N m s/rad; ``--k-imp``, ``--b-imp``) with each feedforward, each
feedforward with a residual also behind the energy-tank guard (``NAME+tank``), in
three kinds of run (docs/passivity.md):

* mallet strikes: many random strike sequences (speeds 1-3 m/s);
* a wall: a stiff one-sided spring-damper pushes the load slowly to +1 rad, lets go,
  then to -1 rad, lets go; the port energy is measured at the contact;
* free ring-downs from displaced states and speeds, nothing touching the load;
* closed probe cycles: a probe pinned to the contact site drives the load around
  +A -> -A -> +A from rest, three times, at three amplitudes and speeds.

On each run, with E(t) the port energy (tau_ext theta_dot integrated) and S(t) the
storage (the load's kinetic and gravity energy behind an ideal torque source, the
virtual spring, the potential of the feedforward's position part, and a guard's
tank), two interval checks (``controllers.interval_check``): the dissipation
inequality S(t2) - S(t1) <= E(t2) - E(t1) + tol over every interval that begins with
the load at rest (S does not book what the SEA holds at speed), and its
output-strict form with STRICT_SHARE of the damping the loop delivers through its
torque loop (B_imp - K_imp lag), acting on the lagged velocity and off where the
command saturates.  The storage uses the clipped law's potential.  A ring-down, and the
motion after each wall release, must also decay.  The verdict is passive only when every check
on every run passes, and the summary says which failed.  The t = 0 form and the
textbook bound of the earlier verdict are kept in the summary for comparison.

C7: on the wall run the position-only ``gp`` is checked again with wrong storage
potentials (the paper's printed formula, the sign-flipped erf potential, none):
the correct erf potential must pass and each wrong one fail.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import testbed

if TYPE_CHECKING:
    from testbed import Wall

from .cli.common import Progress, UsageError
from .cli.registry import scenario_main
from .protocols.impedance import (PASSIVITY_FEEDFORWARDS, ExperimentConfig, configurations, impedance, learned_models,
                                  overcomp_value)
from .protocols.passivity import (B_IMP, K_IMP, RING_DOWN_S, RING_DOWN_STATES, TOL, c7_check, passivity_metrics,
                                  probe_runs, release_decays, ring_down, simulate_passivity, wall_schedule)

NAME = "passivity"
__all__ = ["NAME", "PassivityConfig", "PassivityResult", "run_passivity", "main"]


@dataclass(frozen=True)
class PassivityConfig(ExperimentConfig):
    """Impedance K_imp, B_imp (default K_IMP, B_IMP) with each feedforward (and guard) under ``sequences``
    random strike sequences of ``strikes`` strikes (None: 10 x 24, --quick 3 x 8), the
    wall run and the free ring-downs; ``overcomp`` is c (N m) of coulomb-overcomp and
    beta_hat (N m s/rad) of viscous-overcomp; ``tol`` J."""

    ALLOWED = PASSIVITY_FEEDFORWARDS
    overcomp: float | None = None
    strikes: int | None = None
    sequences: int | None = None
    tol: float = TOL
    K_imp: float = K_IMP
    B_imp: float = B_IMP

    def __post_init__(self):
        super().__post_init__()
        overcomp_value(self.overcomp)
        if self.n_strikes < 1 or self.n_sequences < 1:
            raise UsageError("--strikes and --sequences must be at least 1")
        if not self.tol >= 0:
            raise UsageError(f"--tol must be >= 0 J, got {self.tol}")
        self.check_size()
        if (self.K_imp, self.B_imp) != (K_IMP, B_IMP):
            # the spring stiffness is the model's: this check loads it
            impedance(testbed.Rig(self.model), self.K_imp, self.B_imp, 0.0, None)  # refuses K_imp >= k_s, negative gains

    def simulated_seconds(self) -> float:
        """Per run: the strike sequences, the wall (its schedule's 16.7 s), the ring-downs, the probe cycles (11.6 s)."""
        wall_s, probes_s = 16.7, 11.6
        return self.n_runs * (self.n_sequences * self.duration + wall_s + len(RING_DOWN_STATES) * RING_DOWN_S + probes_s)

    @property
    def n_strikes(self) -> int:
        return self.strikes if self.strikes is not None else (8 if self.quick else 24)

    @property
    def n_sequences(self) -> int:
        return self.sequences if self.sequences is not None else (3 if self.quick else 10)

    @property
    def duration(self) -> float:
        return 1.0 + 1.2 * self.n_strikes  # s: about one strike every 1.2 s


@dataclass(frozen=True)
class PassivityResult:
    """Per feedforward label: the strike runs, the wall run, the ring-downs and the
    metrics with the verdict; the strike sequences; C7 on the wall run of ``gp``; the probe cycles."""

    config: PassivityConfig
    runs: dict = field(repr=False)
    walls: dict = field(repr=False)
    rings: dict = field(repr=False)
    metrics: dict
    sequences: list = field(repr=False)
    wall: Wall = field(repr=False)
    c7: dict | None
    models: dict = field(repr=False)
    classify: object = field(repr=False)
    probes: dict = field(default_factory=dict, repr=False)


def run_passivity(config: PassivityConfig, progress: Progress | None = None) -> PassivityResult:
    """Every feedforward (and guard) through strikes, the wall and ring-downs; no files."""
    overcomp = config.overcomp
    rig = testbed.Rig(config.model)
    models, made = learned_models(config, progress)
    configs = configurations(config.names, config.guards, models, rig, overcomp)
    rng = np.random.default_rng(config.seed)
    sequences = [testbed.random_strikes(config.duration, np.random.default_rng(rng.integers(2**31)), n=config.n_strikes)
                 for _ in range(config.n_sequences)]
    wall, tol = wall_schedule(rig), config.tol
    gains = dict(tol=tol, K_imp=config.K_imp, B_imp=config.B_imp)
    runs, walls, rings, probes, metrics = {}, {}, {}, {}, {}
    for label, make in configs.items():
        runs[label] = [simulate_passivity(rig, make(), config.duration, strikes=strikes, seed=config.seed + k, **gains)
                       for k, strikes in enumerate(sequences)]
        walls[label] = simulate_passivity(rig, make(), len(wall.theta) * rig.dt, wall=wall, seed=config.seed, **gains)
        rings[label] = [ring_down(rig, make(), th0, thd0, **gains) for th0, thd0 in RING_DOWN_STATES]
        probes[label] = probe_runs(rig, make, **gains)
        metrics[label] = m = passivity_metrics(runs[label], walls[label], rings[label], tol,
                                               release_decays(rig, walls[label]), probes[label])
        if progress is not None:
            progress.note(f"passivity {label:>22}: {'passive' if m['passive'] else 'ACTIVE'} "
                          f"({'; '.join(m['decided_by'])})")
    c7 = c7_check(configs["gp"](), walls["gp"], models["gp"][0], tol) if "gp" in walls else None
    return PassivityResult(config, runs, walls, rings, metrics, sequences, wall, c7, models, made, probes)


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
