"""Controllers of the simulated SEA: feedforwards, impedance/PD control, passivity checks.

Plain numpy/scipy; no MuJoCo and no GP classes (a GP enters only as a
``predict_one`` callable and a duck-typed kernel expansion). Sign conventions: theta
in rad (0 hanging down, +CCW), torques in N m positive in +theta, port power
P = tau_ext theta_dot in W flowing into the actuator system, energies in J.
"""
from .errors import (ControllerError, ExpansionMismatchError, FeatureMismatchError,
                     GainError, SignalError, UnknownFeedforwardError)
from .feedforward import (ANALYTIC_MASS_ERROR, FEEDFORWARD_NAMES, AnalyticGravity, CoulombOvercompensation, Feedforward,
                          GPFeedforward, NoFeedforward, ViscousOvercompensation, evaluate_feedforward, make_feedforward)
from .tabulated import FeedforwardTable, TabulatedFeedforward
from .impedance import ImpedanceController, PDPositionController
from .momentum import MomentumObserver
from .guard import BIAS, GAIN_ERROR, GUARD_NAMES, EnergyTank, TankHistory
from .field import DelayedField, FieldFeedforward
from .planar_chain import PlanarChain
from .chain_gravity import ChainGravity
from .tip_evaluation import RenderedTipStiffness, angle_difference, principal_axes, rendered_tip_stiffness, tip_forces
from .vector_impedance import CartesianImpedance, JointImpedance, PotentialFeedforward
from .vector_ports import joint_step_power, tip_step_power
from .vector_tank import VectorEnergyTank, VectorTankHistory
from .vector_credit import VectorCreditTank
from .passivity import (IntervalVerdict, PassivityVerdict, RingDownVerdict, interval_check, ring_down_check,
                        step_energy, step_power, storage_check)
from .passivity import (LoopDamping, Saturation, lagged_damping_work, loop_damping, release_decay_check, saturation,
                        settled)
from learning.potential import (erf_potential, expansion_potential, expansion_torque,
                        paper_potential_as_printed, potential_lower_bound,
                        validate_expansion)

__all__ = [
    "PlanarChain", "ChainGravity", "RenderedTipStiffness", "angle_difference", "principal_axes",
    "rendered_tip_stiffness", "tip_forces", "CartesianImpedance", "JointImpedance", "PotentialFeedforward", "joint_step_power", "tip_step_power",
    "VectorEnergyTank", "VectorTankHistory", "VectorCreditTank",
    "ControllerError", "ExpansionMismatchError", "FeatureMismatchError", "GainError",
    "SignalError", "UnknownFeedforwardError",
    "ANALYTIC_MASS_ERROR", "FEEDFORWARD_NAMES", "AnalyticGravity", "CoulombOvercompensation", "Feedforward", "FeedforwardTable", "GPFeedforward", "TabulatedFeedforward",
    "NoFeedforward", "ViscousOvercompensation", "evaluate_feedforward",
    "make_feedforward",
    "ImpedanceController", "PDPositionController", "MomentumObserver",
    "BIAS", "GAIN_ERROR", "GUARD_NAMES", "EnergyTank", "TankHistory", "DelayedField", "FieldFeedforward",
    "IntervalVerdict", "PassivityVerdict", "RingDownVerdict", "interval_check", "ring_down_check",
    "step_energy", "step_power", "storage_check",
    "LoopDamping", "Saturation", "lagged_damping_work", "loop_damping", "release_decay_check", "saturation", "settled",
    "erf_potential", "expansion_potential", "expansion_torque",
    "paper_potential_as_printed", "potential_lower_bound", "validate_expansion",
]
from .evaluation import PortEnergy, RenderedStiffness, port_energy_check, rendered_stiffness, rms_over  # noqa: E402

__all__ += ["PortEnergy", "RenderedStiffness", "port_energy_check", "rendered_stiffness", "rms_over"]
from .modes import (DEFAULT_DECIMATION, DEFAULT_MIN_SPEED, DEFAULT_PI, DEFAULT_SIGMA_FLOOR,  # noqa: E402
                    SWITCHING_RULES, ModeEstimator, ModeHistory, StorageJumps, SwitchingFeedforward, filter_update)

__all__ += ["DEFAULT_DECIMATION", "DEFAULT_MIN_SPEED", "DEFAULT_PI", "DEFAULT_SIGMA_FLOOR", "SWITCHING_RULES",
            "ModeEstimator", "ModeHistory", "StorageJumps", "SwitchingFeedforward", "filter_update"]
from learning.rigid_body import N_BASIS, V_SMOOTH, RigidBodyModel, rigid_body_basis  # noqa: E402

__all__ += ["N_BASIS", "V_SMOOTH", "RigidBodyModel", "rigid_body_basis"]
