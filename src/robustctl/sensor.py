"""Measurement model: the controller sees y_k = x_{k - delay} + noise (whole samples of delay)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import positive_int, std_vector


@dataclass(frozen=True)
class Sensor:
    """Measurement noise (seeded Gaussian, std per measured channel: per state, or per output of a plant that
    declares outputs) and a delay in samples."""

    noise_std: tuple | float = 0.0
    delay: int = 0

    def __post_init__(self):
        positive_int("sensor.delay", self.delay, minimum=0)
        std_vector("sensor.noise_std", self.noise_std)

    def std_vector(self, nx: int) -> np.ndarray:
        return std_vector("sensor.noise_std", self.noise_std, nx)
