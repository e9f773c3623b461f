"""The simulated series-elastic actuator and arm: model file, rig, sensors, loop.

The rig reads its number of joints n from the model (testbed.joints): the actuator is
n = 1, models/arm2.xml n = 2, through the same rig and loop.

Data flow: model file -> :class:`Rig` -> :func:`run` (with a controller and the
environment's perturbations) -> :class:`Trajectory`.  Knows nothing about learning.

The names below are loaded on first use (PEP 562, by ``lazy_loader``), so importing ``testbed`` does
not import MuJoCo: ``sea`` refuses bad input without it (docs/cli.md, "Fast answers").
"""
import lazy_loader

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
    "tip_probe": ("TipProbe",),
    "exploration": ("PathReference", "ThereAndBack"),
    "chain_energy": ("ChainEnergy", "chain_storage"),
}
# the scientific-Python convention (SPEC 1): __all__ from _EXPORTS, each name imported on first use
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
