"""``sea run stiffness``: render a pure stiffness K_imp = 3.5 N m/rad (paper Fig. 9).

The probe moves the load slowly to +-0.6 rad about theta_0 and back; the rendered
stiffness is the slope of interaction torque against angle, the loading and
unloading branches fitted apart and averaged (docs/design.md section 3), with its error
against 3.5 and the RMS distance from the ideal line, per feedforward.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import controllers  # lazy packages: scipy and MuJoCo are imported when first used
import testbed

from .cli.common import Progress, UsageError
from .cli.estimate import sweep_seconds
from .cli.registry import scenario_main
from .protocols.impedance import ProbeCyclesConfig, RenderResult, impedance, render_all
from .protocols.stiffness import AMPLITUDE, B_IMP, K_IMP, RANGE, SPEED, simulate_stiffness

NAME = "stiffness"
__all__ = ["NAME", "StiffnessConfig", "run_stiffness", "main"]


@dataclass(frozen=True)
class StiffnessConfig(ProbeCyclesConfig):
    """Impedance K_imp (N m/rad), B_imp (N m s/rad) about theta_0 (rad); the probe at
    SPEED rad/s to +-AMPLITUDE about theta_0 and back, ``cycles`` times."""

    K_imp: float = K_IMP
    B_imp: float = B_IMP
    theta_0: float = 0.0

    def __post_init__(self):
        super().__post_init__()
        if abs(self.theta_0) + AMPLITUDE > RANGE:
            raise UsageError(f"--theta-0 {self.theta_0} +- {AMPLITUDE} rad leaves the +-{RANGE} rad range of motion")
        for flag, value, unit in (("--k-imp", self.K_imp, "N m/rad"), ("--b-imp", self.B_imp, "N m s/rad")):
            if not value >= 0 or math.isinf(value):  # decided before the controllers (scipy) are imported
                raise UsageError(f"{flag} {value} {unit}: must be finite and >= 0; a negative gain renders an active "
                                 "(energy-producing) element")
        self.check_size()
        # the spring stiffness is the model's: this check loads it
        impedance(testbed.Rig(self.model), self.K_imp, self.B_imp, self.theta_0, None)  # refuses K_imp >= k_s

    def simulated_seconds(self) -> float:
        lo, hi = self.theta_0 - AMPLITUDE, self.theta_0 + AMPLITUDE
        return self.n_runs * sweep_seconds((self.theta_0, hi) + (lo, hi) * self.n_cycles + (self.theta_0,), SPEED,
                                           0.3, 0.3)

    @property
    def protocol(self) -> dict:
        """The protocol as the summary states it (SI units)."""
        return dict(K_imp=self.K_imp, B_imp=self.B_imp, theta_0=self.theta_0, amplitude_rad=AMPLITUDE,
                    probe_speed_rad_s=SPEED, cycles=self.n_cycles,
                    metric="slope of tau_ext vs theta, branches by direction of motion fitted apart "
                           "and averaged; RMS of tau_ext - K (theta - theta_0)")


def run_stiffness(config: StiffnessConfig, progress: Progress | None = None) -> RenderResult:
    """Every feedforward (and guard) rendering the stiffness; no files written."""
    def one(rig, ff):
        traj, use, _ = simulate_stiffness(rig, ff, K_imp=config.K_imp, B_imp=config.B_imp, theta_0=config.theta_0,
                                     cycles=config.n_cycles, seed=config.seed)
        fit = controllers.rendered_stiffness(traj.theta, traj.tau_ext, traj.theta_dot, K_ideal=config.K_imp,
                                             theta_0=config.theta_0, use=use)
        return traj, use, dict(stiffness_slope=fit.slope, stiffness_error=fit.error,
                               stiffness_relative_error=fit.error / config.K_imp, rms_line_error=fit.rms_line_error,
                               slope_loading_up=fit.slope_up, slope_moving_down=fit.slope_down,
                               friction_band=0.5 * (fit.offset_up - fit.offset_down), warnings=traj.meta["warnings"])

    return render_all(config, one, ("stiffness_slope", "rms_line_error"), progress,
                      lambda n, m: f"stiffness {n:>12}: slope {m['stiffness_slope']:.3f} N m/rad, "
                                   f"RMS line error {m['rms_line_error']:.4f} N m")


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
