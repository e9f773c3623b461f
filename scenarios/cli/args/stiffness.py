"""``sea run stiffness``'s options (scenarios.stiffness)."""
from __future__ import annotations

import argparse

from ...stiffness import StiffnessConfig
from ...protocols.stiffness import B_IMP, K_IMP
from .impedance import add_sweep_arguments, experiment_config_from_args
from .robot import add_robot_argument, arm_config

DESCRIPTION = "``sea run stiffness``: render a pure stiffness K_imp = 3.5 N m/rad (paper Fig. 9)."
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_sweep_arguments(p, StiffnessConfig.ALLOWED, "sweeps -0.6 -> +0.6 -> -0.6")
    p.add_argument("--k-imp", type=float, default=K_IMP, help=f"rendered stiffness in N m/rad (default {K_IMP})")
    p.add_argument("--b-imp", type=float, default=B_IMP, help=f"rendered damping in N m s/rad (default {B_IMP})")
    p.add_argument("--theta-0", type=float, default=0.0, help="rest angle in rad (default 0)")
    add_robot_argument(p, stiffness=True)  # last: --robot arm2 refuses the options above (args/robot.py)


def config_from_args(args: argparse.Namespace) -> StiffnessConfig:
    if (arm := arm_config(args, "stiffness")) is not None:  # --robot arm2: scenarios.arm_runs
        return arm
    return StiffnessConfig(**experiment_config_from_args(args), K_imp=args.k_imp, B_imp=args.b_imp,
                           theta_0=args.theta_0, cycles=args.cycles)
