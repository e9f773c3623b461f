"""``sea run payload-switch``'s options (scenarios.payload_switch)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ...payload_switch import PayloadSwitchConfig

DESCRIPTION = "``sea run payload-switch``: zero impedance while the payload changes (issue 8)."
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--modes-index", type=Path, default=None,
                   help="modes.json of a classify --modes 3 run (default: learn the modes in memory first)")


def config_from_args(args: argparse.Namespace) -> PayloadSwitchConfig:
    return PayloadSwitchConfig(seed=args.seed, quick=args.quick, modes_index=args.modes_index, model=args.model)
