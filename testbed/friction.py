"""Load-joint dry friction that MuJoCo's ``frictionloss`` cannot express alone.

docs/design.md section 2: Coulomb level f_c(theta) = c0 + c1 |m g r sin theta| (friction
grows with the bearing load, so it depends on position), a static level of about
1.3 f_c that decays to f_c above a Stribeck velocity of about 0.1 rad/s.  The rig
writes :meth:`LoadFriction.level` into ``model.dof_frictionloss`` every step, so the
dry friction stays an implicit constraint (it holds at rest instead of chattering)
while its level follows position and velocity.  Viscous friction is the joint's
``damping`` in the model file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = ["LoadFriction"]


@dataclass(frozen=True)
class LoadFriction:
    """Position- and velocity-dependent dry-friction level of the load joint.

    Attributes
    ----------
    c0 : N m, unloaded Coulomb level; None: the model's (the rig takes the load
        joint's ``frictionloss``, 0.05 N m in models/actuator.xml).
    c1 : -, growth with the gravity load |m g r sin theta|.
    mgr : N m, m g r of the load; None: the model's (the rig computes it).
    static_ratio : -, static (breakaway) level over the Coulomb level.
    v_stribeck : rad/s, velocity scale of the decay from static to Coulomb.
    """

    c0: float | None = None
    c1: float = 0.15
    mgr: float | None = None
    static_ratio: float = 1.3
    v_stribeck: float = 0.1

    def __post_init__(self):
        for name in ("c0", "c1", "mgr", "v_stribeck"):
            value = getattr(self, name)
            if value is None and name in ("c0", "mgr"):
                continue
            if not value > 0 and not (name == "c1" and self.c1 == 0):
                raise ValueError(f"LoadFriction.{name} must be positive, got {value}")
        if self.static_ratio < 1:
            raise ValueError(f"LoadFriction.static_ratio must be >= 1, got {self.static_ratio}")

    def resolved(self, *, c0: float, mgr: float) -> LoadFriction:
        """This law with the model's values (N m) where it left c0 or mgr to the model."""
        return replace(self, c0=c0 if self.c0 is None else self.c0,
                       mgr=mgr if self.mgr is None else self.mgr)

    def _check_resolved(self) -> None:
        if self.c0 is None or self.mgr is None:
            raise ValueError("LoadFriction c0 and mgr come from the model: use rig.config.friction, "
                             "or give them (N m) to use the law alone")

    def coulomb(self, theta: float) -> float:
        """Kinetic Coulomb level f_c(theta), N m."""
        self._check_resolved()
        return self.c0 + self.c1 * abs(self.mgr * math.sin(theta))

    def level(self, theta: float, theta_dot: float) -> float:
        """Dry-friction bound at (theta rad, theta_dot rad/s), N m (Stribeck curve)."""
        self._check_resolved()
        v = theta_dot / self.v_stribeck
        return (self.c0 + self.c1 * abs(self.mgr * math.sin(theta))) * (
            1.0 + (self.static_ratio - 1.0) * math.exp(-v * v))
