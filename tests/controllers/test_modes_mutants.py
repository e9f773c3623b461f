"""Tests of ``controllers/modes.py`` written against mutants that survived (issue 22,
docs/testing.md)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers.modes import StorageJumps


def test_storage_jumps_are_an_immutable_result():
    """Kills ``@dataclass(frozen=True)`` of ``StorageJumps`` turned to False (the guide: results
    are immutable, frozen dataclasses)."""
    z = np.zeros(0)
    s = StorageJumps(call=z, theta=z, old=z, new=z, jump=z)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.jump = np.ones(1)
