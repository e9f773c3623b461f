"""``sea run classify``'s options (scenarios.classify); with ``--modes`` the payload-mode
experiment's (scenarios.cli.args.modes)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ...classify import FEATURES, ClassifyConfig
from ...modes import ModesConfig
from ..common import UsageError, add_allow_large_argument
from . import modes as modes_args
from .robot import add_robot_argument, arm_config

DESCRIPTION = "``sea run classify``: separate perturbed samples and fit the inverse dynamics"
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", type=Path, default=None,
                   help="a dataset .npz of the contract in docs/design.md section 5 (default: run identify first)")
    p.add_argument("--features", choices=tuple(FEATURES), default="augmented",
                   help="state whose classification is the headline result (default augmented: "
                        "sgn(theta_dot) lets the GP follow Coulomb friction, paper VI-B)")
    # the payload-mode experiment under this command's name (scenarios.modes: sea run modes)
    modes_args.add_mode_arguments(p, default=None)
    p.add_argument("--select", choices=("standstill", "auto"), default=None,
                   help="choose the SEM's options from the data by their held-out predictive likelihood "
                        "(learning.sem.selection; summary.json 'selection'): standstill, or auto (also the explicit mean)")
    add_allow_large_argument(p)
    add_robot_argument(p)  # last: --robot arm2 refuses the options above (args/robot.py)


def config_from_args(args: argparse.Namespace) -> ClassifyConfig | ModesConfig:
    """ClassifyConfig; with --modes the payload-mode experiment's config (``sea run modes``)."""
    if (arm := arm_config(args, "classify")) is not None:  # --robot arm2: scenarios.arm_runs
        return arm
    if getattr(args, "modes", None) is not None:
        if getattr(args, "select", None) is not None:
            raise UsageError("--select chooses the SEM's options; the payload modes (--modes) have none to choose")
        return modes_args.config_from_args(args)
    if getattr(args, "perturbed", False):
        raise UsageError("--perturbed adds a perturbed state to --modes; without --modes the classifier "
                         "separates perturbed samples anyway")
    return ClassifyConfig(seed=args.seed, dataset=args.dataset, features=getattr(args, "features", "augmented"),
                          model=args.model, allow_large=getattr(args, "allow_large", False),
                          select=getattr(args, "select", None))
