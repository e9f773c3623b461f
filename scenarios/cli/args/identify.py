"""``sea run identify``'s options (scenarios.identify)."""
from __future__ import annotations

import argparse

from testbed.payloads import PayloadError, check_masses  # numpy only: --payloads is checked while parsing

from ...identify import (AMPLITUDE, DEFAULT_DURATION, PASSES, PAYLOAD_DURATION, PAYLOAD_PERIOD, PAYLOAD_SWITCH_EVERY,
                         PLANTS, QUICK_DURATION, IdentifyConfig)
from ...sweep.knobs import knobs
from ..common import add_allow_large_argument
from .robot import add_robot_argument, arm_config

DESCRIPTION = "``sea run identify``: the paper's identification run (Section VII, docs/design.md section 3)."
__all__ = ["DESCRIPTION", "add_arguments", "config_from_args", "FAMILY_KEYS"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--duration", type=float, default=None,
                   help=f"identification length in s (default {DEFAULT_DURATION}: {PASSES} passes, "
                        f"{round(DEFAULT_DURATION * 20)} samples at 20 Hz)")
    p.add_argument("--passes", type=int, default=None,
                   help=f"full sweeps of the range of motion (default {PASSES}: each region crossed {PASSES} times each way; "
                        f"with --payloads one per {PAYLOAD_PERIOD} s)")
    p.add_argument("--amplitude", type=float, default=AMPLITUDE,
                   help=f"sweep amplitude in rad (default {AMPLITUDE})")
    p.add_argument("--no-perturbation", action="store_true", help="no hand pushes (for a clean dataset)")
    p.add_argument("--payloads", type=_masses, default=None, metavar="KG,KG,..",
                   help="payload modes, masses in kg at 0.10 m (0: none), e.g. 0,0.3,0.6; the payload is changed "
                        f"at seeded times and the dataset gains 'mode' (default length then {PAYLOAD_DURATION:g} s, "
                        f"one pass per {PAYLOAD_PERIOD} s)")
    p.add_argument("--switches", type=int, default=None,
                   help=f"payload changes in the run (default: one per {PAYLOAD_SWITCH_EVERY:g} s)")
    p.add_argument("--plant", choices=PLANTS, default="rig",
                   help="rig: the MuJoCo rig (default); ode: the independent ODE plant (testbed.ode_plant)")
    p.add_argument("--family", type=_family, default={}, metavar="KEY=V,..",
                   help="plant-family knobs of IdentifyConfig, e.g. mgr_scale=1.3,torque_bias=0.02,push_shape=step "
                        f"(keys: {', '.join(FAMILY_KEYS)})")
    add_allow_large_argument(p)
    add_robot_argument(p)  # last: --robot arm2 refuses the options above (args/robot.py)


#: --family keys and their types: the sweepable IdentifyConfig fields but the run's length, its
#: pushes' range and the model file (flags of their own).
FAMILY_KEYS = {k: type(default) for k, (_, default) in knobs(IdentifyConfig).items()
               if k not in ("duration", "passes", "model", "push_amplitude", "plant")}


def _family(text: str) -> dict:
    """argparse type of --family: KEY=V pairs, comma-separated (one line on error)."""
    out = {}
    for item in filter(None, text.split(",")):
        key, sep, value = item.partition("=")
        if not sep or key.strip() not in FAMILY_KEYS:
            raise argparse.ArgumentTypeError(f"{item!r}: expected KEY=V with KEY one of {', '.join(FAMILY_KEYS)}")
        try:
            out[key.strip()] = FAMILY_KEYS[key.strip()](value.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{item!r}: {value!r} is not a valid {key.strip()}") from None
    return out


def _masses(text: str) -> tuple[float, ...]:
    """argparse type of --payloads: comma-separated kg, checked (one line)."""
    try:
        masses = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of kg") from None
    try:
        return check_masses(masses)
    except PayloadError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def config_from_args(args: argparse.Namespace) -> IdentifyConfig:
    if (arm := arm_config(args, "identify")) is not None:  # --robot arm2: scenarios.arm_runs
        return arm
    payloads = args.payloads
    default = PAYLOAD_DURATION if payloads is not None else (QUICK_DURATION if args.quick else DEFAULT_DURATION)
    duration = args.duration if args.duration is not None else default
    passes = args.passes
    if passes is None:
        passes = PASSES if payloads is None else max(PASSES, round(duration / PAYLOAD_PERIOD))
    return IdentifyConfig(seed=args.seed, duration=duration, passes=passes, amplitude=args.amplitude,
                          perturb=not args.no_perturbation, model=args.model, payloads=payloads,
                          switches=args.switches, allow_large=args.allow_large, plant=args.plant, **args.family)
