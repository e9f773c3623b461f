"""Query poses of an n-joint model, checked once for every model that takes them (issue 21)."""
from __future__ import annotations

import numpy as np

__all__ = ["query_poses"]


def query_poses(q, n_joints: int) -> np.ndarray:
    """q rad as an (M, n_joints) float array; a pose of another length is refused in one line."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.shape[1] != n_joints:
        raise ValueError(f"need poses with {n_joints} joint angles, got shape {q.shape}")
    return q
