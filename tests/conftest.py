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


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Under ``--dist loadgroup`` (``make test``), a file is one group, as with loadfile (its
    module fixtures are made once), and every file that uses the session's ``sea reproduce
    --quick`` (``reproduced``) joins one group, so that it runs once, not once per worker."""
    shared = {item.path for item in items if "reproduced" in getattr(item, "fixturenames", ())}
    for item in items:
        item.add_marker(pytest.mark.xdist_group("reproduced" if item.path in shared else str(item.path)))
