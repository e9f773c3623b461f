"""Shared fixtures and tolerances for the whole suite.

Package-specific fixtures live in tests/<package>/conftest.py.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest

#: Relative tolerance for closed-form frequency checks (1 kHz semi-implicit
#: integration shifts a 10-16 Hz oscillation by well under 0.5 %).
FREQ_RTOL = 5e-3


@pytest.fixture
def rig():
    """A fresh rig on the default model."""
    from testbed import Rig

    return Rig()
