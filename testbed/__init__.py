"""The simulated series-elastic actuator and arm: model file, rig, sensors, loop.

The rig reads its number of joints n from the model (testbed.joints): the actuator is
n = 1, models/arm2.xml n = 2, through the same rig and loop.

Data flow: model file -> :class:`Rig` -> :func:`run` (with a controller and the
environment's perturbations) -> :class:`Trajectory`.  Knows nothing about learning.

The names below are loaded on first use (PEP 562), so importing ``testbed`` does
not import MuJoCo: ``sea`` refuses bad input without it (docs/cli.md, "Fast answers").
"""
from importlib import import_module

#: submodule -> the public names it provides here
_EXPORTS = {
    "friction": ("LoadFriction",),
    "loop": ("CHANNELS", "Controller", "PhysicsError", "SimulationError", "Trajectory", "run"),
    "model": ("ARM2_MODEL_PATH", "DEFAULT_MODEL_PATH", "REQUIRED", "ModelError", "ModelIds", "compile_model",
              "load_model"),
    "perturbation": ("HandEpisode", "HandPerturbation", "MalletThrow", "ProbeDrive", "Wall", "random_strikes"),
    "rig": ("Rig", "RigConfig"),
    "sensors": ("SensorModel", "lowpass_coefficient"),
    "torque_loop": ("TorqueLoop", "TorqueLoopGains"),
    "payloads": ("MOUNT_RADIUS", "PayloadError", "PayloadRack", "PayloadSchedule"),
    "identification": ("ExplorationReference", "IdentificationSamples", "LabelThresholds", "downsample",
                       "samples_from_signals"),
    "logs": ("LogError", "LogChannel", "resample_log"),
    "joints": ("JointIds",),
    "tip_hand": ("TipHand",),
    "exploration": ("PathReference",),
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}

__all__ = [
    "ARM2_MODEL_PATH", "CHANNELS", "Controller", "DEFAULT_MODEL_PATH", "HandEpisode", "HandPerturbation",
    "LoadFriction", "MalletThrow", "ModelError", "ModelIds", "ProbeDrive", "REQUIRED", "Rig",
    "RigConfig", "SensorModel", "PhysicsError", "SimulationError", "TorqueLoop", "TorqueLoopGains", "Trajectory", "Wall",
    "compile_model", "load_model", "lowpass_coefficient", "random_strikes", "run",
    "MOUNT_RADIUS", "PayloadError", "PayloadRack", "PayloadSchedule",
    "ExplorationReference", "IdentificationSamples", "LabelThresholds", "downsample", "samples_from_signals",
    "LogError", "LogChannel", "resample_log",
    "JointIds", "TipHand", "PathReference",
]


def __getattr__(name: str):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'testbed' has no attribute {name!r}")
    value = getattr(import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
