"""``sea run modes``'s options (scenarios.modes); ``--modes`` and ``--perturbed`` are also
``sea run classify``'s (scenarios.cli.args.classify)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ...modes import FEATURES, MAX_MODES, ModesConfig
from ..common import add_allow_large_argument

DESCRIPTION = ("``sea run modes``: payload modes learned without labels "
               "(also ``sea run classify --modes K|auto``).")
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args", "add_mode_arguments", "mode_count"]


def mode_count(text: str):
    """argparse type of --modes: an integer 1..MAX_MODES or 'auto'."""
    if text == "auto":
        return text
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is neither an integer nor 'auto'") from None
    if not 1 <= k <= MAX_MODES:
        raise argparse.ArgumentTypeError(f"{k} modes: use 1..{MAX_MODES} or 'auto'")
    return k


def add_mode_arguments(p: argparse.ArgumentParser, *, default) -> None:
    """--modes and --perturbed (shared with ``classify --modes``)."""
    p.add_argument("--modes", type=mode_count, default=default, metavar="K|auto",
                   help=f"learn K payload modes (1-{MAX_MODES}), or 'auto' to choose K in 1-4"
                        f"{' (default)' if default == 'auto' else ''}; without --dataset an identify run with "
                        "payloads 0,0.3,0.6 kg comes first (docs/modes.md)")
    p.add_argument("--perturbed", action="store_true",
                   help="a perturbed state beside the modes (and hand pushes in the identify run); "
                        "without it the state is added when the data's evidence calls for it")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", type=Path, default=None,
                   help="a dataset .npz of the contract in docs/design.md section 5 (default: run identify with "
                        "payloads first)")
    p.add_argument("--features", choices=FEATURES, default="augmented",
                   help="state of the per-mode GPs (default augmented)")
    add_mode_arguments(p, default="auto")
    add_allow_large_argument(p)


def config_from_args(args: argparse.Namespace) -> ModesConfig:
    return ModesConfig(seed=args.seed, dataset=args.dataset, features=getattr(args, "features", "augmented"),
                       model=args.model, modes=args.modes, perturbed=getattr(args, "perturbed", False),
                       allow_large=getattr(args, "allow_large", False))
