"""Loading and validating the rig's model file.

The model is a scene, MuJoCo Menagerie style: ``models/scene.xml`` includes the
actuator alone (``models/actuator.xml``) and adds the bench (mallet, probe).  The rig
needs a handful of named elements; a model file from elsewhere (another actuator, a
modified copy) is accepted as long as it has them.  Errors name the file and the
missing element so the user can fix the model, not read a traceback.

The two-joint arm (``models/arm2_scene.xml`` around ``models/arm2.xml``, docs/arm.md)
has other names; :func:`compile_model` compiles it (or any file) with the same errors.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import mujoco

from .joints import JointIds, joint_names

__all__ = ["ARM2_MODEL_PATH", "DEFAULT_MODEL_PATH", "REQUIRED", "ModelError", "ModelIds", "compile_model",
           "load_model"]

def _default_model_path() -> Path:
    """models/scene.xml: inside the installed package (testbed.models), or beside the
    package in a source tree that is on sys.path without being installed."""
    try:
        return Path(str(files("testbed.models") / "scene.xml"))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "models" / "scene.xml"


DEFAULT_MODEL_PATH = _default_model_path()

#: models/arm2_scene.xml: the two-joint series-elastic arm (models/arm2.xml) on its bench
#: (docs/arm.md); the rig reads n = 2 from its names (testbed.joints).
ARM2_MODEL_PATH = DEFAULT_MODEL_PATH.parent / "arm2_scene.xml"

#: Elements the rig resolves by name, by MuJoCo object type.
REQUIRED: dict[str, tuple[str, ...]] = {
    "joint": ("motor_joint", "load_joint", "mallet_joint"),
    "body": ("load", "pad", "mallet", "probe"),
    "site": ("contact",),
    "sensor": ("contact_force", "contact_torque"),
    "tendon": ("spring",),
    "actuator": ("motor",),
    "equality": ("probe_coupling",),
    "geom": ("mallet_head", "striker"),
}

#: Elements that the bench (a scene file) adds around the actuator.
_BENCH = {("joint", "mallet_joint"), ("body", "mallet"), ("body", "probe"),
          ("equality", "probe_coupling"), ("geom", "mallet_head")}


class ModelError(ValueError):
    """The model file is missing, does not compile, or lacks a required element."""


@dataclass(frozen=True)
class ModelIds:
    """Ids and addresses resolved once from the names in :data:`REQUIRED`."""

    motor_qpos: int
    load_qpos: int
    motor_dof: int
    load_dof: int
    mallet_qpos: int  # first of 7 (pos, quat)
    mallet_dof: int  # first of 6
    load_body: int
    pad_body: int
    mallet_body: int
    probe_mocap: int
    contact_site: int
    force_adr: int  # 3 values, site frame
    torque_adr: int  # 3 values, site frame
    spring_tendon: int
    motor_actuator: int
    probe_eq: int
    mallet_head_geom: int
    striker_geom: int
    #: every joint, 1 .. n (the scalar fields above are joint 1's: the only one for n = 1)
    joints: tuple[JointIds, ...] = ()

    @property
    def n(self) -> int:
        """Number of series-elastic joints."""
        return len(self.joints)


def required(names: list[dict[str, str]]) -> dict[str, tuple[str, ...]]:
    """The elements the rig resolves for the joints ``names`` (testbed.joints.joint_names):
    :data:`REQUIRED` for the actuator; per-joint names and no ``load`` body for n > 1."""
    if len(names) == 1 and names[0]["load"] == "load_joint":
        return REQUIRED
    return dict(REQUIRED, joint=tuple(j[r] for j in names for r in ("motor", "load")) + ("mallet_joint",),
                body=tuple(b for b in REQUIRED["body"] if b != "load"),
                tendon=tuple(j["tendon"] for j in names), actuator=tuple(j["actuator"] for j in names))


def _id(model: mujoco.MjModel, kind: str, name: str, path: str,
        req: dict[str, tuple[str, ...]] = REQUIRED) -> int:
    obj = getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}")
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        hint = ("; an actuator file alone has no bench: load a scene that includes it, "
                "like models/scene.xml" if (kind, name) in _BENCH else "")
        raise ModelError(
            f"model {path!r} lacks the {kind} {name!r}; the rig needs "
            + ", ".join(f"{k} {n!r}" for k, ns in req.items() for n in ns) + hint
        )
    return i


def compile_model(path: str | os.PathLike) -> mujoco.MjModel:
    """Compile any MJCF file, with the one-line errors of :func:`load_model` and no
    check of the rig's elements (the arm, models/arm2_scene.xml, has others).

    Raises
    ------
    ModelError : the file is missing or unreadable, or does not compile (the MuJoCo
        message is included).
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"model file not found: {str(p)!r}")
    try:
        return mujoco.MjModel.from_xml_path(str(p))
    except ValueError as exc:  # MuJoCo reports XML and compile errors as ValueError
        msg = " ".join(str(exc).split())
        raise ModelError(f"model file {str(p)!r} does not compile: {msg}") from None


def load_model(path: str | os.PathLike | None = None) -> tuple[mujoco.MjModel, ModelIds]:
    """Compile a scene MJCF file and resolve the rig's element ids, for the n joints its
    names give (testbed.joints: the actuator's ``load_joint`` .., or ``load_k_joint`` ..).

    Parameters
    ----------
    path : path to an MJCF file; default :data:`DEFAULT_MODEL_PATH`.

    Raises
    ------
    ModelError : the file is missing or unreadable, does not compile (the MuJoCo
        message is included), or lacks an element of :data:`REQUIRED`.
    """
    p = Path(path) if path is not None else DEFAULT_MODEL_PATH
    model = compile_model(p)
    s = str(p)
    names = joint_names(model)
    req = required(names)
    for kind, kind_names in req.items():
        for name in kind_names:
            _id(model, kind, name, s, req)
    joint = lambda n: _id(model, "joint", n, s, req)  # noqa: E731
    for n in [j[r] for j in names for r in ("motor", "load")]:
        if model.jnt_type[joint(n)] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"model {s!r}: joint {n!r} must be a hinge")
    _check_bench(model, s)
    joints = tuple(_joint_ids(model, j, s, req) for j in names)
    first = joints[0]
    load_body = _id(model, "body", "load", s) if len(joints) == 1 else joints[-1].load_body
    force = _id(model, "sensor", "contact_force", s)
    torque = _id(model, "sensor", "contact_torque", s)
    ids = ModelIds(
        motor_qpos=first.motor_qpos, load_qpos=first.load_qpos, motor_dof=first.motor_dof, load_dof=first.load_dof,
        mallet_qpos=int(model.jnt_qposadr[joint("mallet_joint")]),
        mallet_dof=int(model.jnt_dofadr[joint("mallet_joint")]),
        load_body=load_body,
        pad_body=_id(model, "body", "pad", s),
        mallet_body=_id(model, "body", "mallet", s),
        probe_mocap=int(model.body_mocapid[_id(model, "body", "probe", s)]),
        contact_site=_id(model, "site", "contact", s),
        force_adr=int(model.sensor_adr[force]),
        torque_adr=int(model.sensor_adr[torque]),
        spring_tendon=first.spring_tendon,
        motor_actuator=first.motor_actuator,
        probe_eq=_id(model, "equality", "probe_coupling", s),
        mallet_head_geom=_id(model, "geom", "mallet_head", s),
        striker_geom=_id(model, "geom", "striker", s),
        joints=joints,
    )
    return model, ids


def _joint_ids(model: mujoco.MjModel, names: dict[str, str], s: str, req) -> JointIds:
    """One joint's ids and addresses (its names: testbed.joints.joint_names)."""
    motor, load = (_id(model, "joint", names[r], s, req) for r in ("motor", "load"))
    return JointIds(motor_qpos=int(model.jnt_qposadr[motor]), load_qpos=int(model.jnt_qposadr[load]),
                    motor_dof=int(model.jnt_dofadr[motor]), load_dof=int(model.jnt_dofadr[load]),
                    load_joint=load, load_body=int(model.jnt_bodyid[load]),
                    spring_tendon=_id(model, "tendon", names["tendon"], s, req),
                    motor_actuator=_id(model, "actuator", names["actuator"], s, req))


def _check_bench(model: mujoco.MjModel, s: str) -> None:
    """The mallet is free, the probe a mocap body, the contact sensors force and torque."""
    if model.jnt_type[_id(model, "joint", "mallet_joint", s)] != mujoco.mjtJoint.mjJNT_FREE:
        raise ModelError(f"model {s!r}: joint 'mallet_joint' must be a free joint")
    if model.body_mocapid[_id(model, "body", "probe", s)] < 0:
        raise ModelError(f"model {s!r}: body 'probe' must be a mocap body (mocap=\"true\")")
    force = _id(model, "sensor", "contact_force", s)
    torque = _id(model, "sensor", "contact_torque", s)
    if model.sensor_type[force] != mujoco.mjtSensor.mjSENS_FORCE or \
            model.sensor_type[torque] != mujoco.mjtSensor.mjSENS_TORQUE:
        raise ModelError(f"model {s!r}: 'contact_force'/'contact_torque' must be force/torque sensors")
