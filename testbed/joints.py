"""The rig's series-elastic joints, read from the model: how many (n) and their ids.

One naming rule covers the actuator and the arm (docs/arm.md section 1):
  n = 1 (models/actuator.xml): ``motor_joint``, ``load_joint``, tendon ``spring``,
        actuator ``motor``;
  n > 1 (models/arm2.xml): ``motor_k_joint``, ``load_k_joint``, ``spring_k``,
        ``motor_k`` for k = 1 .. n, joint 1 nearest the frame.
Ids are resolved once here; the rig and the loop index with them.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco

__all__ = ["JointIds", "joint_names"]


@dataclass(frozen=True)
class JointIds:
    """One series-elastic joint: its motor and load hinges, spring and drive."""

    motor_qpos: int
    load_qpos: int
    motor_dof: int
    load_dof: int
    load_joint: int  # joint id of the load hinge
    load_body: int  # the body the load hinge moves (link k)
    spring_tendon: int
    motor_actuator: int


def joint_names(model: mujoco.MjModel) -> list[dict[str, str]]:
    """Per joint, the names of its elements (the rule above): the 1-DOF names when the
    model has ``load_joint`` or no ``load_1_joint`` (the loader then names what is
    missing), else one entry per ``load_k_joint`` found, k = 1, 2, .."""
    def has(name: str) -> bool:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0
    if has("load_joint") or not has("load_1_joint"):
        return [dict(motor="motor_joint", load="load_joint", tendon="spring", actuator="motor")]
    n = 1
    while has(f"load_{n + 1}_joint"):
        n += 1
    return [dict(motor=f"motor_{k}_joint", load=f"load_{k}_joint", tendon=f"spring_{k}", actuator=f"motor_{k}")
            for k in range(1, n + 1)]
