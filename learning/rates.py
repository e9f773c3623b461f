"""The classifier's time constants at any sample rate: one rule, used by every front end.

The label prior and the leave-window-out are stated per second of data, at the paper's
20 Hz: a prior ``pi`` of staying in a state for one 20 Hz sample is ``pi ** (20 h)`` for one
sample of period ``h`` (s), so that the expected dwell time in seconds is the same at every
rate; a half width ``window_s`` (s) is ``round(window_s / h)`` samples, at least one.
"""
from __future__ import annotations

__all__ = ["WINDOW_S", "PI_20HZ", "REFERENCE_RATE_HZ", "prior_per_sample", "window_samples"]

#: Hz: the rate at which the priors are stated (the paper's sample rate).
REFERENCE_RATE_HZ = 20.0
#: s: the leave-window-out half width (+-5 samples at 20 Hz).
WINDOW_S = 0.25
#: the label prior's persistence per 20 Hz sample (about one switch per second).
PI_20HZ = 0.95


def prior_per_sample(pi_20hz: float, h: float) -> float:
    """The probability of staying in a state for one sample of period ``h`` (s), given
    ``pi_20hz`` for one sample at 20 Hz."""
    return float(float(pi_20hz) ** (REFERENCE_RATE_HZ * float(h)))


def window_samples(window_s: float, h: float) -> int:
    """The leave-window-out half width in samples for a half width ``window_s`` (s)."""
    return max(1, int(round(float(window_s) / float(h))))
