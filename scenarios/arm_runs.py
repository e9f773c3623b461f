"""The 1-DOF scenarios on the two-joint arm: ``sea run X --robot arm2`` (docs/arm.md section 13).

``identify``, ``classify``, ``zero-impedance``, ``stiffness`` and ``passivity`` with
``--robot arm2`` get an :class:`ArmRunConfig` from their options (scenarios/cli/args/
robot.py) and the registry runs it here, not in the actuator's module:

* identify: ``run_identify_arm`` (the quasi-static covering path with tip pushes);
* classify: the same run separated by ``learning.VectorSeparation``, one label per
  sample, with ``VectorOracle`` beside it (docs/arm.md section 10);
* zero-impedance: ``run_arm_zero_impedance`` with the learned ``GradientFieldGP``;
* stiffness: ``run_arm_stiffness`` of the commanded 2 x 2 ``K_tip`` (N/m) with it;
* passivity: ``scenarios.protocols.arm_passivity``.

``quick`` halves the identification run (identify 24.75 s, the learned potential's 16.5 s)
except for classify, whose separation needs its 990 samples (docs/arm.md sections 10, 11).  Config, Result and ``run_arm_runs``
only; the files are scenarios/report/arm_runs.py.  Importing this module is light (the
command line builds the Config before any numerics).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

import controllers  # lazy packages: their modules (scipy, MuJoCo, the GPs) load on first use
import testbed

from .protocols.arm_passivity import ArmPassivityConfig, run_arm_passivity, wall_rig
from .protocols.arm_rendering import (ArmStiffnessConfig, ArmZeroConfig, arm_chain, identification_samples,
                                      learned_potential, run_arm_stiffness, run_arm_zero_impedance)
from .cli.common import UsageError, check_seed
from .protocols.arm_identify import DURATION, MODEL_DURATION, ArmIdentifyConfig, run_identify_arm, separate

__all__ = ["ARM_SCENARIOS", "DEFAULT_K_TIP", "ArmRunConfig", "ArmRunResult", "run_arm_runs"]

ARM_SCENARIOS = ("identify", "classify", "zero-impedance", "stiffness", "passivity")
#: N/m: arm_rendering's commanded stiffness (eigenvalues 150 and 60, stiff axis at 30 degrees)
DEFAULT_K_TIP = (127.5, 38.97114317029974, 38.97114317029974, 82.5)


@dataclass(frozen=True)
class ArmRunConfig:
    """scenario : one of ARM_SCENARIOS; seed : every random draw; quick : see the module;
    model : the arm's MJCF scene (None: models/arm2_scene.xml); K_tip : (K11, K12, K21,
    K22) N/m for stiffness (None: DEFAULT_K_TIP)."""

    #: every ``--robot arm2`` command runs this experiment (scenarios.cli.registry)
    EXPERIMENT: ClassVar[str] = "arm_runs"

    scenario: str
    seed: int = 0
    quick: bool = False
    model: object = None
    K_tip: tuple | None = None
    robot: str = "arm2"

    def __post_init__(self):
        if self.scenario not in ARM_SCENARIOS:
            raise UsageError(f"--robot arm2 runs {', '.join(ARM_SCENARIOS)}, not {self.scenario!r}")
        check_seed(self.seed)
        if self.model is not None and not Path(self.model).is_file():
            raise UsageError(f"--model: no MJCF scene at {str(self.model)!r} (default: models/arm2_scene.xml)")
        if self.K_tip is not None and self.scenario != "stiffness":
            raise UsageError("--K-tip is for sea run stiffness --robot arm2")

    @property
    def identification_s(self) -> float:
        """s of the identification run the separation (classify, identify) or the learned potential uses."""
        full = DURATION if self.scenario in ("identify", "classify") else MODEL_DURATION
        return full if self.scenario == "classify" or not self.quick else 0.5 * full


@dataclass(frozen=True)
class ArmRunResult:
    """config; chain : the tip's kinematics (controllers.PlanarChain); main : the trajectory
    the recording shows; out : the scenario's own result (ArmIdentifyResult, a dict of
    the separation, ArmZeroResult, ArmStiffnessResult or ArmPassivityResult)."""

    config: ArmRunConfig
    chain: object
    main: object
    out: object


def _separation(ident) -> dict:
    s = ident.samples
    sep, sem = separate(s)
    return dict(sep, membership=sem.membership_, t=s.t, label=s.label)


def _stiffness_config(config: ArmRunConfig, chain, rig):
    """arm_rendering's config of K_tip (its eigenvalues and stiff axis), refused (UsageError)
    where J' K J at x_0 reaches the springs' stiffness, as ``run_arm_stiffness`` would."""
    K = np.array(config.K_tip or DEFAULT_K_TIP, float).reshape(2, 2)
    w, angle = controllers.principal_axes(K)
    cfg = ArmStiffnessConfig(eigenvalues=(float(w[1]), float(w[0])), angle=angle, seed=config.seed)
    J = chain.jacobian(np.array(cfg.pose, float))
    top, k_s = float(np.linalg.eigvalsh(J.T @ K @ J).max()), float(min(rig.k_springs))
    if top >= k_s:
        raise UsageError(f"--K-tip: J' K J at x_0 reaches {top:.1f} N m/rad, not below the springs' {k_s:g} N m/rad "
                         "(an SEA renders stiffness below its spring's): lower K")
    return cfg


def run_arm_runs(config: ArmRunConfig, progress=None) -> ArmRunResult:
    """Run ``config.scenario`` on the arm."""
    rig = testbed.Rig(config.model or testbed.ARM2_MODEL_PATH)
    chain = arm_chain(rig)
    note = progress.note if progress is not None else (lambda text: None)
    name = config.scenario
    if name in ("identify", "classify"):
        ident = run_identify_arm(ArmIdentifyConfig(seed=config.seed, duration=config.identification_s), rig)
        out = ident if name == "identify" else dict(_separation(ident), identification=ident)
        return ArmRunResult(config, chain, ident.traj, out)
    if name == "passivity":
        res = run_arm_passivity(ArmPassivityConfig(seed=config.seed, identification_s=config.identification_s),
                                rigs=(rig, wall_rig()), progress=progress)
        return ArmRunResult(config, chain, res.runs[res.config.feedforwards[0]][0].traj, res)
    stiffness = _stiffness_config(config, chain, rig) if name == "stiffness" else None  # refused before the fit
    learned = learned_potential(identification_samples(config.seed, config.identification_s, rig))
    note(f"{name} --robot arm2: the gradient field fitted")
    if name == "zero-impedance":
        res = run_arm_zero_impedance(ArmZeroConfig(seed=config.seed), learned, rig)
        return ArmRunResult(config, chain, res.runs["gradient-field"][0], res)
    res = run_arm_stiffness(stiffness, learned, rig)
    return ArmRunResult(config, chain, res.traj, res)
