"""``sea run zero-impedance``'s options (scenarios.zero_impedance)."""
from __future__ import annotations

import argparse

from ...zero_impedance import ZeroImpedanceConfig
from ...protocols.zero_impedance import SPEED
from .impedance import add_sweep_arguments, experiment_config_from_args
from .robot import add_robot_argument, arm_config

DESCRIPTION = "``sea run zero-impedance``: render zero impedance (paper Fig. 8, docs/design.md section 3)."
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_sweep_arguments(p, ZeroImpedanceConfig.ALLOWED, "back-and-forth sweeps")
    p.add_argument("--speed", type=float, default=SPEED, help=f"probe speed in rad/s (default {SPEED})")
    add_robot_argument(p)  # last: --robot arm2 refuses the options above (args/robot.py)


def config_from_args(args: argparse.Namespace) -> ZeroImpedanceConfig:
    if (arm := arm_config(args, "zero-impedance")) is not None:  # --robot arm2: scenarios.arm_runs
        return arm
    return ZeroImpedanceConfig(**experiment_config_from_args(args), speed=args.speed, cycles=args.cycles)
