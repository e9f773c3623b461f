"""The simulated series-elastic actuator: model file, rig, sensors, loop.

Data flow: model file -> :class:`Rig` -> :func:`run` (with a controller and the
environment's perturbations) -> :class:`Trajectory`.  Knows nothing about learning.
"""
from .friction import LoadFriction
from .loop import CHANNELS, Controller, PhysicsError, SimulationError, Trajectory, run
from .model import DEFAULT_MODEL_PATH, REQUIRED, ModelError, ModelIds, load_model
from .payloads import MOUNT_RADIUS, PayloadError, PayloadRack, PayloadSchedule
from .perturbation import HandEpisode, HandPerturbation, MalletThrow, ProbeDrive, Wall, random_strikes
from .rig import Rig, RigConfig
from .sensors import SensorModel, lowpass_coefficient
from .torque_loop import TorqueLoop, TorqueLoopGains

__all__ = [
    "CHANNELS", "Controller", "DEFAULT_MODEL_PATH", "HandEpisode", "HandPerturbation",
    "LoadFriction", "MalletThrow", "ModelError", "ModelIds", "ProbeDrive", "REQUIRED", "Rig",
    "RigConfig", "SensorModel", "PhysicsError", "SimulationError", "TorqueLoop", "TorqueLoopGains", "Trajectory", "Wall",
    "load_model", "lowpass_coefficient", "random_strikes", "run",
    "MOUNT_RADIUS", "PayloadError", "PayloadRack", "PayloadSchedule",
]
from .identification import ExplorationReference, IdentificationSamples, LabelThresholds, downsample  # noqa: E402

__all__ += ["ExplorationReference", "IdentificationSamples", "LabelThresholds", "downsample"]
