"""Sensor models of the rig: what a real controller gets to see.

Encoders are quantised (docs/design.md section 2: at 2^14 counts/rev one count of spring
deflection is 0.0115 N m, so 2^18 is the default), the spring torque is computed from
the two quantised encoders as a real SEA torque sensor does, plus white noise.
Velocity is never measured: it is a filtered difference of the load encoder.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SensorModel", "lowpass_coefficient"]


def lowpass_coefficient(cutoff_hz: float, dt: float) -> float:
    """Smoothing factor a of the first-order filter y += a (x - y) for a cutoff in Hz.

    Exact discretisation of 1 / (tau s + 1): a = 1 - exp(-dt / tau), tau = 1 / (2 pi f).
    """
    if not cutoff_hz > 0:
        raise ValueError(f"filter cutoff must be positive, got {cutoff_hz} Hz")
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


@dataclass(frozen=True)
class SensorModel:
    """Encoder resolution, torque-sensor noise and the velocity estimate's filter.

    Attributes
    ----------
    encoder_bits : counts per revolution = 2**encoder_bits (both encoders).
    tau_noise : N m, standard deviation of white noise on the spring torque.
    velocity_cutoff_hz : Hz, first-order low-pass on the encoder difference that
        gives the controllers theta_dot.
    """

    encoder_bits: int = 18
    tau_noise: float = 0.005
    velocity_cutoff_hz: float = 100.0

    def __post_init__(self):
        if not 8 <= int(self.encoder_bits) <= 32:
            raise ValueError(f"encoder_bits must be in [8, 32], got {self.encoder_bits}")
        if self.tau_noise < 0:
            raise ValueError(f"tau_noise must be >= 0 N m, got {self.tau_noise}")
        if not self.velocity_cutoff_hz > 0:
            raise ValueError(f"velocity_cutoff_hz must be positive, got {self.velocity_cutoff_hz}")

    @property
    def encoder_step(self) -> float:
        """rad per encoder count."""
        return 2.0 * math.pi / 2**int(self.encoder_bits)

    def quantise(self, angle: np.ndarray | float) -> np.ndarray | float:
        """Angle as an encoder with :attr:`encoder_step` resolution reads it, rad."""
        q = self.encoder_step
        return np.round(np.asarray(angle) / q) * q

    def torque_noise(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n samples of torque-sensor noise, N m (drawn up front: the 1 kHz loop only indexes)."""
        return rng.normal(0.0, self.tau_noise, n) if self.tau_noise > 0 else np.zeros(n)
