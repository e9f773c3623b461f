"""Shared fixtures and tolerances for the whole suite.

Package-specific fixtures live in tests/<package>/conftest.py.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")
# One BLAS thread in every worker and every `sea` it starts: `make test` runs two xdist workers
# on the machine's two cores, and a BLAS pool per worker on top oversubscribes them (the
# sweep's workers do the same, scenarios/sweep/engines.py).  It is also the thread count of
# every recorded figure (docs/reproduce/README.md).  Set before numpy is first imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest

#: Relative tolerance for closed-form frequency checks (1 kHz semi-implicit
#: integration shifts a 10-16 Hz oscillation by well under 0.5 %).
FREQ_RTOL = 5e-3


@pytest.fixture
def rig():
    """A fresh rig on the default model."""
    from testbed import Rig

    return Rig()


#: The order files are handed to the workers in (``make test``: ``--dist loadfile
#: --no-loadscope-reorder``, so that xdist keeps it instead of sorting files by their number of
#: tests): one file that needs the session's ``sea reproduce --quick`` first (its worker computes
#: it, once, for all: tests/scenarios/conftest.py, about 2 min), then the longest files that need
#: none and a third of the others, so that the other worker is busy meanwhile instead of waiting
#: on the lock, then the files that need it, then the rest (the long ones early: no worker
#: begins one near the end).
LONG_FILES = ("tests/test_install.py", "tests/scenarios/test_browser_view.py", "tests/scenarios/test_sweep.py",
              "tests/scenarios/test_processes.py", "tests/learning/test_physical_modes.py",
              "tests/scenarios/test_arm_rendering.py")
#: the share of the other files that runs before the files that need the reproduce
BEFORE_SHARED = 1 / 3


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Files in the order of ``LONG_FILES``' comment; each file's tests stay together and in order."""
    root = config.rootpath
    needs = {item.path for item in items if "reproduced" in getattr(item, "fixturenames", ())}
    first = min(needs, default=None)
    others = list(dict.fromkeys(item.path for item in items
                                if item.path not in needs and item.path.relative_to(root).as_posix() not in LONG_FILES))
    early = set(others[: int(len(others) * BEFORE_SHARED)])

    def rank(item):
        name = item.path.relative_to(root).as_posix()
        if item.path == first:
            return 0
        if name in LONG_FILES:
            return 1 + LONG_FILES.index(name)
        group = 0 if item.path in early else 1 if item.path in needs else 2
        return 1 + len(LONG_FILES) + group

    items.sort(key=rank)  # stable
