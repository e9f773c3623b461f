"""Controllers of the simulated SEA: feedforwards, impedance/PD control, passivity checks.

Plain numpy/scipy; no MuJoCo and no GP classes (a GP enters only as a
``predict_one`` callable and a duck-typed kernel expansion). Sign conventions: theta
in rad (0 hanging down, +CCW), torques in N m positive in +theta, port power
P = tau_ext theta_dot in W flowing into the actuator system, energies in J.

The names below are loaded on first use (PEP 562, by ``lazy_loader``), as in ``learning``
and ``testbed``: ``import controllers`` imports none of its modules, so a scenario module
can import the package at its top and still refuse bad input before scipy loads
(docs/cli.md, "Fast answers").  The storage potentials and the rigid-body basis are
``learning``'s numpy-only modules (the data flow puts them there) and are named here too.
"""
import importlib

import lazy_loader

#: submodule -> the public names it provides here
_EXPORTS = {
    "errors": ("ControllerError", "ExpansionMismatchError", "FeatureMismatchError", "GainError", "SignalError",
               "UnknownFeedforwardError"),
    "feedforward": ("ANALYTIC_MASS_ERROR", "FEEDFORWARD_NAMES", "AnalyticGravity", "CoulombOvercompensation",
                    "Feedforward", "GPFeedforward", "NoFeedforward", "ViscousOvercompensation",
                    "evaluate_feedforward", "make_feedforward"),
    "tabulated": ("FeedforwardTable", "TabulatedFeedforward"),
    "impedance": ("ImpedanceController", "PDPositionController"),
    "momentum": ("MomentumObserver",),
    "guard": ("BIAS", "GAIN_ERROR", "GUARD_NAMES", "EnergyTank", "TankHistory"),
    "field": ("DelayedField", "FieldFeedforward"),
    "planar_chain": ("PlanarChain",),
    "chain_gravity": ("ChainGravity",),
    "tip_evaluation": ("RenderedTipStiffness", "angle_difference", "principal_axes", "rendered_tip_stiffness",
                       "tip_forces"),
    "vector_impedance": ("CartesianImpedance", "JointImpedance", "PotentialFeedforward"),
    "vector_ports": ("joint_step_power", "tip_step_power"),
    "vector_tank": ("VectorEnergyTank", "VectorTankHistory"),
    "vector_credit": ("VectorCreditTank",),
    "passivity": ("IntervalVerdict", "PassivityVerdict", "RingDownVerdict", "interval_check", "ring_down_check",
                  "step_energy", "step_power", "storage_check", "LoopDamping", "Saturation", "lagged_damping_work",
                  "loop_damping", "release_decay_check", "saturation", "settled"),
    "evaluation": ("PortEnergy", "RenderedStiffness", "port_energy_check", "rendered_stiffness", "rms_over"),
    "modes": ("DEFAULT_DECIMATION", "DEFAULT_MIN_SPEED", "DEFAULT_PI", "DEFAULT_SIGMA_FLOOR", "SWITCHING_RULES",
              "ModeEstimator", "ModeHistory", "StorageJumps", "SwitchingFeedforward", "filter_update"),
}
#: learning's numpy-only modules -> the names the controllers' users take from here
_FROM_LEARNING = {
    "learning.potential": ("erf_potential", "expansion_potential", "expansion_torque", "paper_potential_as_printed",
                           "potential_lower_bound", "validate_expansion"),
    "learning.rigid_body": ("N_BASIS", "V_SMOOTH", "RigidBodyModel", "rigid_body_basis"),
}
_OWN_GETATTR, _, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
__all__ = sorted(__all__ + [name for names in _FROM_LEARNING.values() for name in names])
_LEARNING_NAME = {name: module for module, names in _FROM_LEARNING.items() for name in names}


def __getattr__(name: str):
    if name in _LEARNING_NAME:
        value = getattr(importlib.import_module(_LEARNING_NAME[name]), name)
        globals()[name] = value
        return value
    return _OWN_GETATTR(name)


def __dir__():
    return list(__all__)
