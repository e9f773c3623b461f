"""DisturbanceSEM's scalar defaults, importable without numpy or scipy: the one source that
the estimator (learning.sem.multimodal) and the sweep's ``sem.*`` keys (scenarios/sweep/options.py)
read.  Why these values: docs/learning.md."""
from __future__ import annotations

__all__ = ["N_ITER", "BURN_IN", "THRESHOLD_C", "SIGMA_N_FLOOR", "MAP_THRESHOLD"]

#: SEM iterations per chain, and how many of them are discarded before averaging.
N_ITER = 24
BURN_IN = 12
#: robust sigmas of the "threshold" chain initialisation.
THRESHOLD_C = 2.5
#: lower bound of the nominal GP's sigma_n, in standardised units (x std(tau)).
SIGMA_N_FLOOR = 0.02
#: labels_ = membership_ > this: the MAP label.
MAP_THRESHOLD = 0.5
