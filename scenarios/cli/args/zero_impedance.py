"""``sea run zero-impedance``'s options (scenarios.zero_impedance)."""
from __future__ import annotations

import argparse

from ...zero_impedance import SPEED, ZeroImpedanceConfig
from .impedance import add_sweep_arguments, experiment_config_from_args

DESCRIPTION = "``sea run zero-impedance``: render zero impedance (paper Fig. 8, docs/design.md section 3)."
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_sweep_arguments(p, ZeroImpedanceConfig.ALLOWED, "back-and-forth sweeps")
    p.add_argument("--speed", type=float, default=SPEED, help=f"probe speed in rad/s (default {SPEED})")


def config_from_args(args: argparse.Namespace) -> ZeroImpedanceConfig:
    return ZeroImpedanceConfig(**experiment_config_from_args(args), speed=args.speed, cycles=args.cycles)
