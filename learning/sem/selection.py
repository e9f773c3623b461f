"""The separation's options chosen from the data by a stated criterion (issue 18).

``select="auto"`` in ``learning.classify`` fits ``DisturbanceSEM`` once per candidate of
``CANDIDATES`` (the standstill rule, and optionally the explicit mean) and keeps the
candidate with the highest **held-out predictive log-likelihood of the data under the
fitted two-state model**,

    L_c = log p(tau | Theta_c) = log sum_w p(w) prod_t p(tau_t | w_t, Theta_c),

with the leave-window-out emissions of paper eq. (22) from the candidate's final nominal
GP and sigma_d (``DisturbanceSEM.emissions_``: each sample predicted without the nominal
samples within +-window of it, so L_c is a held-out likelihood, not a training fit),
the labels summed out by the forward recursion of the sticky chain.  So that the
candidates are scored on the same samples, L_c counts only the samples moving under
every candidate's standstill rule (the others add 0 to every candidate).

What was measured on the tuning box (scenarios/protocols/families.py: tune-rig, tune-rig-2x, seeds
2000-2005; docs/learning.md "Options chosen from the data"): the criterion prefers the
explicit rigid-body mean on every dataset, while the zero-mean GP separates as well or
better there and keeps more samples in the reference regime (the figures: that section). A
better density model of tau is not a better separator, so the mean is **not** among the
default candidates (``MEAN_CANDIDATES`` adds it, for comparison); the standstill rule is.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mean_model import STANDSTILL_SPEED, standstill_mask
from .sampler import _forward

__all__ = ["CANDIDATES", "MEAN_CANDIDATES", "CRITERION", "Selection", "heldout_loglik", "select_fit"]

#: The default candidates: the standstill rule at the SEM's speed or at the hard regime's 0.05 rad/s.
CANDIDATES = ({"standstill_speed": STANDSTILL_SPEED}, {"standstill_speed": 0.05})
#: With the explicit rigid-body mean (and its label threshold, LABEL_THRESHOLD): for comparison only.
MEAN_CANDIDATES = CANDIDATES + ({"mean": "rigid-body", "standstill_speed": STANDSTILL_SPEED},
                                {"mean": "rigid-body", "standstill_speed": 0.05})
CRITERION = ("held-out predictive log-likelihood log p(tau | Theta) of the two-state model with "
             "leave-window-out emissions, labels summed out, on the samples moving under every candidate")


@dataclass(frozen=True)
class Selection:
    """The choice: ``chosen`` (the options kept), ``records`` (per candidate its options and
    criterion value, nats), ``criterion`` (what was maximised), ``samples_scored``."""

    chosen: dict
    records: tuple
    criterion: str
    samples_scored: int

    def as_json(self) -> dict:
        return dict(chosen=_jsonable(self.chosen), criterion=self.criterion, samples_scored=self.samples_scored,
                    candidates=[dict(options=_jsonable(r["options"]), heldout_loglik=r["heldout_loglik"])
                                for r in self.records])


def _jsonable(options: dict) -> dict:
    return {k: (None if v is None else v) for k, v in options.items()}


def heldout_loglik(emissions: np.ndarray, scored: np.ndarray, pi: float) -> float:
    """log sum_w p(w) prod_t p(tau_t | w_t) (nats) of the sticky two-state chain (stay
    ``pi``) with ``emissions`` (n, 2) counted where ``scored`` and 0 elsewhere."""
    ll = np.where(np.asarray(scored, bool)[:, None], np.asarray(emissions, float), 0.0)
    return float(_forward(np.ascontiguousarray(ll), float(pi))[1])


def select_fit(fit, theta_dot: np.ndarray, pi: float, candidates=CANDIDATES):
    """(fitted DisturbanceSEM, Selection): ``fit(options)`` returns a fitted DisturbanceSEM
    for one candidate's options; the one with the highest ``heldout_loglik`` on the samples
    moving under every candidate is kept (the first on a tie)."""
    if not candidates:
        raise ValueError("select_fit needs at least one candidate")
    speeds = [c.get("standstill_speed", STANDSTILL_SPEED) for c in candidates]
    scored = np.ones(len(theta_dot), bool)
    for v in speeds:
        scored &= standstill_mask(theta_dot, v)
    fits, records = [], []
    for c in candidates:
        sem = fit(dict(c))
        fits.append(sem)
        records.append(dict(options=dict(c), heldout_loglik=heldout_loglik(sem.emissions_, scored, pi)))
    best = int(np.argmax([r["heldout_loglik"] for r in records]))
    return fits[best], Selection(dict(candidates[best]), tuple(records), CRITERION, int(scored.sum()))
