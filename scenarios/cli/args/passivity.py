"""``sea run passivity``'s options (scenarios.passivity)."""
from __future__ import annotations

import argparse

from ...protocols.impedance import COULOMB_C, PASSIVITY_FEEDFORWARDS, VISCOUS_BETA_HAT, overcomp_value
from ...passivity import PassivityConfig
from ...protocols.passivity import B_IMP, K_IMP, TOL
from .impedance import add_feedforward_arguments, add_guard_argument, experiment_config_from_args
from .robot import add_robot_argument, arm_config

DESCRIPTION = "``sea run passivity``: is each impedance controller passive? (paper Fig. 10, Sec. VI)"
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_feedforward_arguments(p, PASSIVITY_FEEDFORWARDS)
    add_guard_argument(p)
    p.add_argument("--overcomp", default=None,
                   help=f"c in N m for coulomb-overcomp (default {COULOMB_C}) and beta_hat in N m s/rad for "
                        f"viscous-overcomp (default {VISCOUS_BETA_HAT})")
    p.add_argument("--strikes", type=int, default=None, help="strikes per sequence (default 24, --quick 8)")
    p.add_argument("--sequences", type=int, default=None,
                   help="independent random strike sequences per feedforward (default 10, --quick 3)")
    p.add_argument("--tol", type=float, default=TOL, help=f"passivity tolerance in J (default {TOL})")
    p.add_argument("--k-imp", type=float, default=K_IMP, help=f"rendered stiffness in N m/rad (default {K_IMP})")
    p.add_argument("--b-imp", type=float, default=B_IMP, help=f"rendered damping in N m s/rad (default {B_IMP})")
    add_robot_argument(p)  # last: --robot arm2 refuses the options above (args/robot.py)


def config_from_args(args: argparse.Namespace) -> PassivityConfig:
    if (arm := arm_config(args, "passivity")) is not None:  # --robot arm2: scenarios.arm_runs
        return arm
    return PassivityConfig(**experiment_config_from_args(args), overcomp=overcomp_value(getattr(args, "overcomp", None)),
                           strikes=args.strikes, sequences=args.sequences, tol=args.tol,
                           K_imp=getattr(args, "k_imp", K_IMP), B_imp=getattr(args, "b_imp", B_IMP))
