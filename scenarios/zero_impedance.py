"""``sea run zero-impedance``: render zero impedance (paper Fig. 8, docs/design.md section 3).

K_imp = 0: a probe pinned to the contact site drives the load back and forth at a
constant angular velocity over the range of motion; the interaction torque it feels
is what the feedforward failed to compensate (gravity, friction).  The metric is the
RMS interaction torque over the constant-velocity stretches, per feedforward.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

from .cli.common import Progress, UsageError
from .cli.estimate import sweep_seconds
from .cli.registry import scenario_main
from .protocols.impedance import ProbeCyclesConfig, RenderResult, render_all
from .protocols.zero_impedance import RANGE, SETTLE, SPEED, simulate_zero_impedance, zero_impedance_metrics

NAME = "zero-impedance"
__all__ = ["NAME", "ZeroImpedanceConfig", "run_zero_impedance", "main"]


@dataclass(frozen=True)
class ZeroImpedanceConfig(ProbeCyclesConfig):
    """K_imp = B_imp = 0; the probe at +-``speed`` rad/s over +-RANGE rad, ``cycles``
    back-and-forth sweeps."""

    speed: float = SPEED

    def __post_init__(self):
        super().__post_init__()
        if not 0 < self.speed <= 2.0:
            raise UsageError(f"--speed must be in (0, 2] rad/s (faster leaves no constant-velocity stretch "
                             f"over the range), got {self.speed}")
        self.check_size()

    def simulated_seconds(self) -> float:
        return self.n_runs * sweep_seconds((-RANGE,) + (RANGE, -RANGE) * self.n_cycles, self.speed, 0.2, 0.3)

    @property
    def protocol(self) -> dict:
        """The protocol as the summary states it (SI units)."""
        return dict(K_imp=0.0, B_imp=0.0, probe_speed_rad_s=self.speed, range_rad=[-RANGE, RANGE],
                    cycles=self.n_cycles, settle_s=SETTLE, metric="RMS of tau_ext over constant-velocity stretches (N m)")


def run_zero_impedance(config: ZeroImpedanceConfig, progress: Progress | None = None) -> RenderResult:
    """Every feedforward (and guard) rendering zero impedance; no files written."""
    def one(rig, ff):
        traj, mask, _ = simulate_zero_impedance(rig, ff, speed=config.speed, cycles=config.n_cycles, seed=config.seed)
        return traj, mask, zero_impedance_metrics(traj, mask)

    return render_all(config, one, ("rms_interaction_torque",), progress,
                      lambda n, m: f"zero-impedance {n:>12}: RMS interaction torque {m['rms_interaction_torque']:.4f} N m")


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
