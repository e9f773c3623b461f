"""A hand pushing the tip's contact pad of an n-joint rig in random directions.

The 1-DOF hand (:class:`testbed.perturbation.HandPerturbation`) pushes with a torque
about the one axis; on an arm a person pushes the tip with a force, in any direction of
the arm's plane.  :class:`TipHand` keeps the 1-DOF hand's episodes (onset, duration,
shape, the protocol's share of time) with the amplitude in N, and gives each episode a
direction in the x-z plane.  The loop applies f(t) at the pad's centre of mass
(``xfrc_applied``); the per-joint ground truth is tau_hand = J(q)^T f, logged per step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .perturbation import HandPerturbation

__all__ = ["TipHand", "TIP_PUSH_N"]

#: N: the range of a tip push's magnitude (ARM choice, docs/arm.md section 4): 0.3-2.5 N
#: at the arm's 0.35 m reach is about the actuator's 0.1-0.8 N m at its shoulder.
TIP_PUSH_N = (0.3, 2.5)


@dataclass(frozen=True)
class TipHand:
    """Episodes of pushes (``hand``: amplitudes in N) and one direction per episode
    (rad in the x-z plane: f = |f| (cos a, 0, sin a), a = 0 along +x)."""

    hand: HandPerturbation
    directions: tuple[float, ...]

    def __post_init__(self):
        if len(self.directions) != len(self.hand.episodes):
            raise ValueError(f"TipHand needs one direction per episode: {len(self.directions)} for "
                             f"{len(self.hand.episodes)}")
        if not all(math.isfinite(a) for a in self.directions):
            raise ValueError("TipHand directions must be finite angles (rad)")

    @classmethod
    def random(cls, duration: float, rng: np.random.Generator, *, amplitude: tuple[float, float] = TIP_PUSH_N,
               **kwargs) -> "TipHand":
        """The 1-DOF protocol's episodes (``HandPerturbation.random``, its keywords) in N,
        then a uniform direction per episode, drawn after them from the same generator."""
        hand = HandPerturbation.random(duration, rng, amplitude=amplitude, **kwargs)
        # magnitudes positive: the direction carries the sign
        episodes = tuple(type(e)(e.onset, e.duration, abs(e.amplitude), e.shape) for e in hand.episodes)
        hand = HandPerturbation(episodes, hand.ramp)
        return cls(hand, tuple(float(a) for a in rng.uniform(0.0, 2.0 * math.pi, len(episodes))))

    def force(self, t: np.ndarray) -> np.ndarray:
        """World force on the pad at times t (s), N, shape (len(t), 3)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((len(t), 3))
        for e, a in zip(self.hand.episodes, self.directions):
            mag = HandPerturbation((e,), self.hand.ramp).torque(t)
            out[:, 0] += mag * math.cos(a)
            out[:, 2] += mag * math.sin(a)
        return out

    def share_of(self, duration: float) -> float:
        """Fraction of a run of ``duration`` s spent pushing."""
        return self.hand.share_of(duration)
