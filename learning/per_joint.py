"""One GP per joint on the pose: the baseline of the arm's position-only feedforward (issue 21, item 3a).

tau_a(q) ~ GP for each joint a separately, every GP on the whole pose q.  Each fits its joint
well, but the field (tau_1, ..., tau_n)(q) they make together need not be a gradient: its
work around a closed loop in q is not zero (docs/arm.md section 7 measures it), so it has no
potential for the passivity argument, which ``GradientFieldGP`` has by construction.
"""
from __future__ import annotations

import numpy as np

from .gp.regressor import GaussianProcess
from .poses import query_poses

__all__ = ["PerJointGP"]


class PerJointGP:
    """``n`` independent ``GaussianProcess`` regressions, joint a's torque on the pose q.

    gp : keyword arguments of each ``GaussianProcess`` (kernel options, bounds, seed).
    Fitted state: ``models_`` (one GaussianProcess per joint), ``n_joints_``.
    """

    def __init__(self, **gp):
        self.gp = dict(gp)

    def fit(self, q, tau) -> "PerJointGP":
        """Poses q rad and joint torques tau N m, both (N, n); returns self."""
        q, tau = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
        if q.ndim != 2 or tau.shape != q.shape:
            raise ValueError(f"need q and tau as (samples, joints) arrays of one shape, got {q.shape} and {tau.shape}")
        self.models_ = tuple(GaussianProcess(**self.gp).fit(q, tau[:, a]) for a in range(q.shape[1]))
        self.n_joints_ = q.shape[1]
        return self

    def predict(self, q) -> np.ndarray:
        """tau(q) N m, (M, n): each joint's posterior mean."""
        if not hasattr(self, "models_"):
            raise RuntimeError("PerJointGP is not fitted: call fit(q, tau) first")
        q = query_poses(q, self.n_joints_)
        return np.stack([m.predict(q) for m in self.models_], axis=1)

    #: The feedforward's name for the same map, as ``GradientFieldGP.gradient``.
    gradient = predict
