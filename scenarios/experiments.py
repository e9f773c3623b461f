"""What the three impedance experiments share: feedforward choice, learned models,
the controller, and the storage function of a run.

The learned models come from ``classify`` (``model.npz`` on the nominal state for
``gp``, ``model_sgn.npz`` on the augmented state for ``gp-sgn``): given with
``--gp-model`` / ``--gp-sgn-model``, or made by running ``classify`` first into
``OUT/classify``.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from controllers import (AnalyticGravity, FEEDFORWARD_NAMES, GPFeedforward, ImpedanceController,
                         NoFeedforward, TabulatedFeedforward, ViscousOvercompensation)
from testbed import Rig

from .common import UsageError

__all__ = ["RENDER_FEEDFORWARDS", "PASSIVITY_FEEDFORWARDS", "DESIGN_MGR", "ANALYTIC_MASS_ERROR",
           "VISCOUS_BETA_HAT", "add_feedforward_arguments", "feedforward_names", "learned_models",
           "make_feedforward_for", "controller_potential", "physical_energy"]

RENDER_FEEDFORWARDS = ("none", "analytic", "gp", "gp-sgn")
PASSIVITY_FEEDFORWARDS = RENDER_FEEDFORWARDS + ("viscous-overcomp",)
#: m g r from the design values (0.73 kg, 0.10 m), what a lab would compute by hand.
DESIGN_MGR = 0.73 * 9.81 * 0.10
#: A realistic parameter error of the hand-made model: 10 % on the mass.
ANALYTIC_MASS_ERROR = 0.10
#: Over-compensated viscous friction, N m s/rad: far above the true 0.01 + B_imp, so
#: clearly active (DESIGN.md section 2: use 0.3-0.5).
VISCOUS_BETA_HAT = 0.4
MODEL_FILES = {"gp": "model.npz", "gp-sgn": "model_sgn.npz"}
MODEL_FEATURES = {"gp": 3, "gp-sgn": 4}


def add_feedforward_arguments(p: argparse.ArgumentParser, allowed: tuple[str, ...]) -> None:
    p.add_argument("--feedforward", default="all",
                   help=f"one of {', '.join(allowed)}, a comma-separated list, or 'all' (default)")
    p.add_argument("--gp-model", type=Path, default=None,
                   help="learned model on the nominal state (classify's model.npz); default: run classify first")
    p.add_argument("--gp-sgn-model", type=Path, default=None,
                   help="learned model on the augmented state (classify's model_sgn.npz)")


def feedforward_names(arg: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    """Parse --feedforward; unknown names are a usage error listing the valid ones."""
    if arg == "all":
        return allowed
    names = tuple(n.strip() for n in arg.split(",") if n.strip())
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        known = f" (known to controllers: {', '.join(FEEDFORWARD_NAMES)})" if bad and bad[0] in FEEDFORWARD_NAMES else ""
        raise UsageError(f"unknown feedforward {', '.join(map(repr, bad)) or repr(arg)} for this experiment; "
                         f"choose from: {', '.join(allowed)}, or all{known}")
    return names


def learned_models(args: argparse.Namespace, out: Path, names: tuple[str, ...], progress) -> dict:
    """Load (or make, by running classify) the GP models the chosen feedforwards need."""
    need = [n for n in names if n in MODEL_FILES]
    if not need:
        return {}
    from learning import load_model

    paths = {"gp": args.gp_model, "gp-sgn": args.gp_sgn_model}
    for n in need:
        if paths[n] is not None and not Path(paths[n]).is_file():
            raise UsageError(f"--{n}-model: no model file at {str(paths[n])!r}")
    missing = [n for n in need if paths[n] is None]
    if missing:
        from . import classify

        cdir = out / "classify"
        progress.note(f"no learned model given: running classify first into {cdir}")
        classify.execute(argparse.Namespace(seed=args.seed, out=cdir, quick=args.quick, model=args.model,
                                            dataset=None), progress)
        for n in missing:
            paths[n] = cdir / MODEL_FILES[n]
    models = {}
    for n in need:
        gp = load_model(paths[n])
        if gp.n_features_in_ != MODEL_FEATURES[n]:
            raise UsageError(
                f"model file {str(paths[n])!r} has {gp.n_features_in_} features {gp.feature_names_}, but the "
                f"'{n}' feedforward needs {MODEL_FEATURES[n]} "
                f"({'theta, theta_dot, theta_ddot, sgn(theta_dot)' if n == 'gp-sgn' else 'theta, theta_dot, theta_ddot'}); "
                f"pass classify's {MODEL_FILES[n]}")
        models[n] = (gp, Path(paths[n]))
    return models


def make_feedforward_for(name: str, models: dict, *, branch_evaluation: bool = True):
    """The feedforward object for a name (the learned ones wrap the GP's fast path).

    ``branch_evaluation``: evaluate the GP on the data's motion branches at their
    median speed (``controllers.GPFeedforward``, ``branch_speed``) instead of the
    paper's literal theta_dot = 0, which lies between the branches with no data.
    """
    if name == "none":
        return NoFeedforward()
    if name == "analytic":
        return AnalyticGravity(DESIGN_MGR, mass_error=ANALYTIC_MASS_ERROR)
    if name == "viscous-overcomp":
        return ViscousOvercompensation(VISCOUS_BETA_HAT)
    gp = models[name][0]
    v = gp.branch_speed() if branch_evaluation else 0.0
    if name == "gp":
        expansion = gp.branch_average_expansion(v) if v > 0 else gp.position_expansion()
        exact = GPFeedforward(gp.predict_one, gp.n_features_in_, expansion=expansion, branch_speed=v)
    else:
        exact = GPFeedforward(gp.predict_one, gp.n_features_in_, use_sgn=True, branch_speed=v)
    # 1 kHz fast path: a spline table checked against the exact mean to 1e-9 N m
    return TabulatedFeedforward(exact)


def impedance(rig: Rig, K_imp: float, B_imp: float, theta_0: float, ff) -> ImpedanceController:
    """Joint impedance on the rig's spring-torque loop; K_imp >= k_s is refused."""
    return ImpedanceController(K_imp, B_imp, theta_0, ff, k_spring=rig.k_spring, tau_max=rig.tau_max)


def controller_potential(ctrl: ImpedanceController, theta: np.ndarray) -> tuple[np.ndarray, bool]:
    """U(theta) of the controller along a run (J), and whether it includes the feedforward.

    A feedforward that depends on theta_dot (gp-sgn, viscous-overcomp) has no
    potential: then only the virtual spring's is counted, and whatever energy the
    feedforward injects shows up as a negative passivity margin.
    """
    theta = np.asarray(theta)
    total = ctrl.total_potential(theta)
    return (total, True) if total is not None else (np.asarray(ctrl.potential(theta), float), False)


def physical_energy(rig: Rig, traj) -> np.ndarray:
    """Physical part of the storage function along a run (load kinetic + gravity), J.

    See :meth:`testbed.Rig.storage_energy` for why the SEA's internal energy is out.
    """
    return rig.storage_energy(traj.theta, traj.theta_dot)
