"""The explicit mean's basis against its closed form (issue 22, tools/mutants.py on
learning/sem/mean_model.py).  Each test names the defects it kills."""
import numpy as np
import pytest

from learning.sem.mean_model import STRIBECK_SPEED, mean_basis
from learning.rigid_body import rigid_body_basis


def test_the_stribeck_terms_are_the_sign_columns_times_the_gaussian_dip():
    """Kills STRIBECK_SPEED changed from the rig's 0.1 rad/s (docs/design.md section 2), the
    dip's square made a cube or a first power, and the Stribeck columns built on the wrong
    rigid-body column (s and |sin theta| s are columns 3 and 5): at theta_dot = +-0.05 and
    +-0.1 rad/s, e = exp(-1/4) and exp(-1)."""
    assert STRIBECK_SPEED == 0.1
    theta = np.array([0.4, -0.9, 1.2, -0.3])
    theta_dot = np.array([0.05, -0.05, 0.1, -0.1])
    theta_ddot = np.array([0.5, -1.0, 2.0, 0.0])
    B = mean_basis(theta, theta_dot, theta_ddot)
    H = rigid_body_basis(theta, theta_dot, theta_ddot)
    assert B.shape == (4, 8)
    np.testing.assert_array_equal(B[:, :6], H)
    e = np.exp(-np.array([0.25, 0.25, 1.0, 1.0]))
    s = H[:, 3]
    assert np.all(np.abs(s) > 0.1)  # the smoothed sign is not 0 at these speeds
    np.testing.assert_allclose(B[:, 6], s * e, rtol=1e-14)
    np.testing.assert_allclose(B[:, 7], np.abs(np.sin(theta)) * s * e, rtol=1e-12)
