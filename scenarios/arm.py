"""The two-joint arm in one run (issue 21 item 5, first part): ``sea run arm``.

On ``models/arm2_scene.xml`` (docs/arm.md): an identification run with tip pushes, whose
perturbed samples ``learning.VectorSeparation`` separates with one label per sample
(``VectorOracle`` beside it; section 10); a there-and-back run without pushes, on which
``GradientFieldGP`` learns the potential; with it, zero impedance at the tip against the
analytic chain gravity with a 10 % mass error, and the commanded 2 x 2 Cartesian
stiffness fitted back from the probe (section 9); and with it the passivity protocol at
the tip (strikes, a wall, ring-downs; section 12) for none, the gradient field, a planted
curl and the curl inside each tank.  Config, Result and ``run_arm`` only:
the options are ``scenarios/cli/args/arm.py``, the files ``scenarios/report/arm.py``.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import testbed  # a lazy package: MuJoCo loads on first use

from .protocols.arm_rendering import (ArmStiffnessConfig, ArmStiffnessResult, ArmZeroConfig, ArmZeroResult, arm_chain,
                                      identification_samples, learned_potential, run_arm_stiffness,
                                      run_arm_zero_impedance)
from .cli.common import UsageError, check_seed
from .cli.registry import scenario_main
from .protocols.arm_passivity import ArmPassivityConfig, ArmPassivityResult, run_arm_passivity, wall_rig
from .protocols.arm_identify import (DURATION, MODEL_DURATION, ArmIdentifyConfig, ArmIdentifyResult, run_identify_arm,
                                     separate)

if TYPE_CHECKING:
    from controllers import PlanarChain

__all__ = ["NAME", "ArmConfig", "ArmResult", "run_arm"]

NAME = "arm"


@dataclass(frozen=True)
class ArmConfig:
    """seed : every random draw (pushes, sensor noise); quick : accepted for every scenario's
    sake, the same run (the separation needs its whole identification run, docs/arm.md
    section 10, so it is not shortened); model : MJCF scene (None:
    models/arm2_scene.xml)."""

    seed: int = 0
    quick: bool = False
    model: object = None

    def __post_init__(self):
        check_seed(self.seed)
        if self.model is not None and not Path(self.model).is_file():
            raise UsageError(f"--model: no MJCF scene at {str(self.model)!r} (default: models/arm2_scene.xml)")


@dataclass(frozen=True)
class ArmResult:
    """The pushed identification run, its separation (``separation``: kept, caught of the
    SEM and the oracle; ``membership`` P(perturbed) per sample; ``sigma_d`` N m^2), the
    tip rendering and the passivity runs with the learned potential, and the chain's
    kinematics (``chain``)."""

    config: ArmConfig
    chain: PlanarChain
    identification: ArmIdentifyResult = field(repr=False)
    separation: dict
    membership: np.ndarray = field(repr=False)
    sigma_d: np.ndarray
    zero: ArmZeroResult
    stiffness: ArmStiffnessResult
    passivity: ArmPassivityResult = field(repr=False)


def run_arm(config: ArmConfig, progress=None) -> ArmResult:
    """Identification with pushes and their separation, then the learned potential's tip rendering."""
    rig = testbed.Rig(config.model or testbed.ARM2_MODEL_PATH)
    note = progress.note if progress is not None else (lambda text: None)
    ident = run_identify_arm(ArmIdentifyConfig(seed=config.seed, duration=DURATION), rig)
    sep, sem = separate(ident.samples)
    note(f"arm: separation kept {sep['sem']['kept']:.3f}, caught {sep['sem']['caught']:.3f} "
         f"(oracle {sep['oracle']['kept']:.3f} / {sep['oracle']['caught']:.3f})")
    learned = learned_potential(identification_samples(config.seed, MODEL_DURATION, rig))
    zero = run_arm_zero_impedance(ArmZeroConfig(seed=config.seed), learned, rig)
    note("arm: zero impedance at the tip, RMS force " + ", ".join(f"{k} {v:.3f} N" for k, v in zero.rms_force.items()))
    stiffness = run_arm_stiffness(ArmStiffnessConfig(seed=config.seed), learned, rig)
    passivity = run_arm_passivity(ArmPassivityConfig(seed=config.seed), learned=learned, rigs=(rig, wall_rig()),
                                  progress=progress)
    return ArmResult(config, arm_chain(rig), ident, sep, sem.membership_, sem.sigma_d_, zero, stiffness, passivity)


main = scenario_main(NAME)

if __name__ == "__main__":
    sys.exit(main())
