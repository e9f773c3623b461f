"""``--robot``: which plant a 1-DOF scenario's command runs on (docs/cli.md, "--robot arm2").

``sea run identify | classify | zero-impedance | stiffness | passivity`` take
``--robot actuator`` (default: the scenario as it was) or ``--robot arm2``: then
``config_from_args`` returns a ``scenarios.arm_runs.ArmRunConfig`` instead of the
scenario's own Config, and the registry runs and presents it with the arm's modules
(scenarios/arm_runs.py, scenarios/report/arm_runs.py).  The arm takes the common options
(--seed, --quick, --model: its scene, --out, --overwrite) and, for stiffness, ``--K-tip``;
any other option set away from its default is refused in one line naming it.  Light: no
numerics are imported to decide.
"""
from __future__ import annotations

import argparse
import math

from ..common import UsageError

__all__ = ["ROBOTS", "add_robot_argument", "arm_config", "parse_K_tip"]

ROBOTS = ("actuator", "arm2")
#: options the arm takes beyond --robot (argparse dests)
_COMMON = {"seed", "out", "quick", "model", "overwrite", "robot"}


def add_robot_argument(p: argparse.ArgumentParser, *, stiffness: bool = False) -> None:
    """--robot (and, for stiffness, --K-tip); call last in ``add_arguments`` so that every
    option before it is known for the arm's refusal."""
    p.add_argument("--robot", choices=ROBOTS, default="actuator",
                   help="the plant: actuator (default, models/scene.xml) or arm2, the two-joint arm "
                        "(models/arm2_scene.xml; docs/arm.md section 13)")
    if stiffness:
        p.add_argument("--K-tip", dest="K_tip", default=None, metavar="K11,K12,K21,K22",
                       help="--robot arm2: the commanded 2 x 2 Cartesian stiffness at the tip in N/m, symmetric "
                            "positive definite (default 127.5,39,39,82.5: eigenvalues 150 and 60, stiff axis at "
                            "30 degrees)")
    # every option's default and name, for the arm's one-line refusal of the actuator's options
    p.set_defaults(_robot_options={a.dest: (a.default, a.option_strings[0]) for a in p._actions
                                   if a.option_strings and a.dest != "help"})


def parse_K_tip(text: str) -> tuple[float, float, float, float]:
    """'K11,K12,K21,K22' (N/m) -> four floats, refused unless symmetric positive definite."""
    try:
        K = tuple(float(x) for x in text.split(","))
    except ValueError:
        K = ()
    if len(K) != 4 or not all(math.isfinite(k) for k in K):
        raise UsageError(f"--K-tip takes four numbers K11,K12,K21,K22 in N/m, got {text!r}")
    k11, k12, k21, k22 = K
    if abs(k12 - k21) > 1e-9 * max(1.0, max(abs(k) for k in K)):
        raise UsageError(f"--K-tip must be symmetric (K12 = K21; an asymmetric stiffness makes energy around a "
                         f"loop), got K12 {k12:g}, K21 {k21:g} N/m")
    if not (k11 > 0 and k11 * k22 - k12 * k21 > 0):  # Sylvester's criterion for a 2 x 2 matrix
        raise UsageError(f"--K-tip must be positive definite, got {text!r} N/m (determinant "
                         f"{k11 * k22 - k12 * k21:g}, K11 {k11:g})")
    return K


def arm_config(args: argparse.Namespace, scenario: str):
    """The ``ArmRunConfig`` for ``--robot arm2`` (None for the actuator, after refusing
    the arm's own options there)."""
    options = getattr(args, "_robot_options", {})
    if getattr(args, "robot", "actuator") != "arm2":
        if getattr(args, "K_tip", None) is not None:
            raise UsageError("--K-tip is the arm's Cartesian stiffness: it needs --robot arm2 (the actuator's "
                             "stiffness is --k-imp)")
        return None
    allowed = _COMMON | ({"K_tip"} if scenario == "stiffness" else set())
    for dest, (default, name) in options.items():
        if dest not in allowed and getattr(args, dest, default) != default:
            raise UsageError(f"{name} is an option of the actuator's {scenario}; --robot arm2 does not take it "
                             "(docs/arm.md section 13)")
    K = parse_K_tip(args.K_tip) if getattr(args, "K_tip", None) is not None else None
    from ...arm_runs import ArmRunConfig  # light: a dataclass (no numerics)

    return ArmRunConfig(scenario=scenario, seed=args.seed, quick=args.quick, model=args.model, K_tip=K)
