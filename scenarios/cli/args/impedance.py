"""The options the three impedance experiments share (zero-impedance, stiffness,
passivity): feedforward choice, learned model files, guard, sweep cycles."""
from __future__ import annotations

import argparse
from pathlib import Path

from ...protocols.impedance import ProbeCyclesConfig

__all__ = ["add_feedforward_arguments", "add_guard_argument", "add_sweep_arguments", "experiment_config_from_args"]


def add_feedforward_arguments(p: argparse.ArgumentParser, allowed: tuple[str, ...]) -> None:
    p.add_argument("--feedforward", default="all",
                   help=f"one of {', '.join(allowed)}, a comma-separated list, or 'all' (default)")
    p.add_argument("--gp-model", type=Path, default=None,
                   help="learned model on the nominal state (classify's model.npz); default: run classify first")
    p.add_argument("--gp-sgn-model", type=Path, default=None,
                   help="learned model on the augmented state (classify's model_sgn.npz)")
    p.add_argument("--allow-large", action="store_true",
                   help="run even when the estimated time or memory is past the limit (docs/cli.md section 4)")


def add_guard_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--guard", default=None,
                   help="passivity guard(s) for feedforwards with a velocity-dependent residual: none, tank, "
                        "or a comma-separated list (default: each such feedforward with and without the energy "
                        "tank, the guarded one reported as NAME+tank; position-only ones run unguarded)")


def add_sweep_arguments(p: argparse.ArgumentParser, allowed: tuple[str, ...], what: str) -> None:
    """--feedforward, --guard and --cycles of a sweeping rendering experiment."""
    add_feedforward_arguments(p, allowed)
    add_guard_argument(p)
    p.add_argument("--cycles", type=int, default=None,
                   help=f"{what} (default {ProbeCyclesConfig.CYCLES}, --quick {ProbeCyclesConfig.QUICK_CYCLES})")


def experiment_config_from_args(args: argparse.Namespace) -> dict:
    """The ``ExperimentConfig`` fields from parsed arguments, for a subclass to complete."""
    return dict(feedforward=args.feedforward, guard=getattr(args, "guard", None), gp_model=args.gp_model,
                gp_sgn_model=args.gp_sgn_model, seed=args.seed, quick=args.quick, model=args.model,
                allow_large=getattr(args, "allow_large", False))
