"""The detection side of a sweep's task as configs: the classifier's options (``sem.*``), the
momentum observers' (``momentum.*``) and the task's preset (``task.*``).

Schemas, not instantiated: their sweepable fields (scenarios.sweep.knobs) are the sweep keys beside ``identify.*``
(scenarios.identify.IdentifyConfig); the defaults are the estimators' own constants
(learning.sem.defaults, learning.rates, learning.sem.mean_model), so that a spec without a
key runs exactly what ``sea run classify`` runs.  Numpy-free apart from
learning.sem.mean_model's import of numpy.
"""
from __future__ import annotations

from dataclasses import dataclass

from learning.sem.mean_model import STANDSTILL_SPEED
from learning.rates import PI_20HZ, WINDOW_S
from learning.sem.defaults import BURN_IN, MAP_THRESHOLD, N_ITER, SIGMA_N_FLOOR, THRESHOLD_C

from ..protocols.families import FAMILIES
from .knobs import choice, number, sweepable

__all__ = ["SemOptions", "MomentumOptions", "TaskOptions"]


@dataclass(frozen=True)
class SemOptions:
    """The classifier's options (the SEM's; ``features``, ``window_s`` and ``pi`` also the
    baselines' and the oracle's), stated per second of data (learning.rates)."""

    features: str = sweepable("augmented", choice("nominal", "augmented"),
                              "classifier state (augmented adds sgn(theta_dot))")
    window_s: float = sweepable(WINDOW_S, number(0.0, 2.0, lo_open=True), "leave-window-out half width, s")
    pi: float = sweepable(PI_20HZ, number(0.5, 1.0, lo_open=True, hi_open=True),
                          "label prior stay probability per 20 Hz sample")
    n_iter: int = sweepable(N_ITER, number(2, 500, integer=True), "SEM iterations per chain")
    burn_in: int = sweepable(BURN_IN, number(1, 499, integer=True), "SEM iterations discarded")
    threshold_c: float = sweepable(THRESHOLD_C, number(0.0, 20.0, lo_open=True),
                                   "robust sigmas of the SEM's threshold initialisation")
    sigma_n_floor: float = sweepable(SIGMA_N_FLOOR, number(0.0, 1.0, lo_open=True),
                                     "lower bound of the nominal GP's sigma_n, x std(tau)")
    sampler_seed: int = sweepable(0, number(0, 2**31, integer=True), "seed of the SEM's sampler")
    mean: str = sweepable("none", choice("none", "rigid-body"),
                          "the SEM's nominal mean: none (zero-mean GP) or rigid-body (explicit basis, docs/sweeps.md)")
    label_threshold: float = sweepable(MAP_THRESHOLD, number(0.0, 1.0, lo_open=True, hi_open=True),
                                       "P(perturbed) above which the SEM labels a sample perturbed; the default 0.5 "
                                       "is not passed on, so the SEM chooses it from the data (learning.sem.threshold)")
    select: str = sweepable("none", choice("none", "standstill", "auto"),
                            "the SEM's options chosen from the data (learning.sem.selection): none, standstill, auto")
    standstill_speed: float = sweepable(STANDSTILL_SPEED, number(0.0, 10.0, lo_open=True),
                                        "rad/s below which a sample is standstill (no say in its label)")


@dataclass(frozen=True)
class MomentumOptions:
    """The generalized-momentum observers' options (controllers.MomentumObserver)."""

    gain: float | None = sweepable(None, number(0.0, 999.0, lo_open=True),
                                   "observer bandwidth K_O, 1/s (default: the observer's own)")
    threshold: float = sweepable(0.0, number(0.0, 10.0), "threshold, N m (0 = median + 2.5 robust sigmas)")


@dataclass(frozen=True)
class TaskOptions:
    """The task's preset: a plant family of scenarios/protocols/families.py, whose knobs and hard regime
    replace the task's ``identify.*`` values."""

    family: str = sweepable("", choice("", *FAMILIES), "a plant family of scenarios/protocols/families.py ('' = none): "
                            "its knobs and the hard regime replace those of the task")
