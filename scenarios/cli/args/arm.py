"""``sea run arm``'s options (scenarios.arm): the common ones (--seed, --quick, --model, --out)."""
from __future__ import annotations

import argparse

DESCRIPTION = ("``sea run arm``: the two-joint arm: separation of tip pushes with one label per sample, the learned "
               "potential's zero impedance and 2 x 2 Cartesian stiffness at the tip (docs/arm.md sections 9-10).")
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """No options beyond the common ones; --model is the arm's scene (default models/arm2_scene.xml)."""


def config_from_args(args: argparse.Namespace):
    from ...arm import ArmConfig  # numpy: after the cheap checks of the common options

    return ArmConfig(seed=args.seed, quick=args.quick, model=args.model)
