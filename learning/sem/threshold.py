"""The label threshold of ``DisturbanceSEM`` chosen from the data (issue 18).

``labels_`` = P(perturbed) > t.  Before issue 18, t was 1/2 (the MAP label) with the
zero-mean GP and 0.9 with the explicit mean, both chosen on the project's own tuning
seeds.  A threshold is a choice of *which split* of the data the fit reports; here it is
chosen by the same stated criterion that chooses the chain (``learning.sem.chain_choice``):

1. for each candidate t of ``THRESHOLD_CANDIDATES``, the split w_t = (P(perturbed) > t)
   of the kept chain's membership;
2. its **held-out predictive log-likelihood** L_t (``chain_choice.split_score``): the
   nominal GP with the kept chain's hyperparameters (fixed) on the split's moving nominal
   samples, sigma_d by maximum likelihood on its moving perturbed ones, every moving
   sample predicted by the leave-window-out emissions of paper eq. (22), the labels
   summed out by the forward recursion of the sticky chain (paper Sec. IV-B, eq. (16)):
   L_t = log sum_w p(w) prod_t p(tau_t | w_t, Theta, w_t-split);
3. the t of highest L_t is kept; candidates whose splits are equal, or within
   ``TIE_NATS`` of the best, go to the one nearest the MAP label 1/2 (no evidence, no move).

Why it can tell: a sample labelled nominal trains the nominal GP, so a push left in the
nominal set bends the GP and the other visits of its region are predicted worse; an
unpushed sample labelled perturbed lowers sigma_d toward the noise and is missing from
the GP, so the pushes are told from noise worse.  The sample's own emission is the same
either way (leave-window-out), so L_t does not simply reward the larger nominal set.

Planted tests (tests/learning/test_threshold.py): one membership vector with an
ambiguous block (P(perturbed) 0.6-0.8), once with a push planted on that block (the
right threshold is 1/2) and once without (the right one is above the block): the
criterion picks each.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chain_choice import split_key, split_score

__all__ = ["THRESHOLD_CANDIDATES", "THRESHOLD_CRITERION", "TIE_NATS", "ThresholdChoice", "choose_threshold"]

#: The candidate thresholds on P(perturbed): the MAP label and two more cautious ones.
THRESHOLD_CANDIDATES = (0.5, 0.7, 0.9)
#: nats: a candidate within this of the best counts as tied (the one nearest 1/2 wins).
TIE_NATS = 1.0
THRESHOLD_CRITERION = ("held-out predictive log-likelihood of the moving samples (leave-window-out emissions of "
                       "eq. (22), labels summed out) of the split P(perturbed) > t, under the kept chain's "
                       "hyperparameters; ties within 1 nat go to the threshold nearest 1/2")


@dataclass(frozen=True)
class ThresholdChoice:
    """``chosen`` (the threshold t), ``candidates`` (the t tried), ``scores`` (nats per
    candidate, ``THRESHOLD_CRITERION``; NaN where the split left too few nominal samples),
    ``criterion``."""
    chosen: float
    candidates: tuple
    scores: tuple
    criterion: str = THRESHOLD_CRITERION

    def as_json(self) -> dict:
        return dict(chosen=self.chosen, candidates=list(self.candidates),
                    scores_nats=[None if not np.isfinite(v) else float(v) for v in self.scores],
                    criterion=self.criterion)


def choose_threshold(membership, fit_fixed, X, y, moving, window: int, pi: float, sd_bounds, sd_start,
                     min_nominal: int, mean=None, candidates=THRESHOLD_CANDIDATES, fits=None,
                     correlated: bool = False) -> ThresholdChoice:
    """``ThresholdChoice`` for P(perturbed) ``membership`` (n,) (module doc).
    ``fit_fixed(X, y)`` fits the nominal GP with fixed hyperparameters; ``mean(train)`` is
    the explicit mean fitted on ``train`` (None: zero); a split with fewer than
    ``min_nominal`` nominal samples is not scored; ``fits`` (dict): each scored split's GP
    under its nominal mask's bytes (``chain_choice.split_score``)."""
    memb = np.asarray(membership, float)
    cands = tuple(float(t) for t in candidates)
    if not cands or not all(0.0 < t < 1.0 for t in cands):
        raise ValueError(f"threshold candidates must lie in (0, 1), got {candidates!r}")
    scores, seen = [], {}
    for t in cands:
        labels = (memb > t).astype(np.int8)
        ok = np.count_nonzero(labels == 0) >= int(min_nominal)
        key = (ok, split_key(labels, moving, sd_start))
        if key in seen:  # the same split where it counts (the moving samples): the same score
            scores.append(seen[key])
            continue
        v = (split_score(fit_fixed, X, y, labels, moving, window, pi, sd_bounds, sd_start, mean, fits, correlated)
             if ok else float("nan"))
        seen[key] = v
        scores.append(v)
    finite = [v for v in scores if np.isfinite(v)]
    if not finite:
        return ThresholdChoice(0.5 if 0.5 in cands else cands[0], cands, tuple(scores))
    top = max(finite)
    tied = [t for t, v in zip(cands, scores) if np.isfinite(v) and v >= top - TIE_NATS]
    return ThresholdChoice(min(tied, key=lambda t: abs(t - 0.5)), cands, tuple(scores))
