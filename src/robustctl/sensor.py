"""Measurement model: the controller sees y_k = x_{k - delay} + noise (whole samples of delay)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import as_vector, fail, positive_int


@dataclass(frozen=True)
class Sensor:
    """Full-state measurement with seeded Gaussian noise (std per state) and a delay in samples."""

    noise_std: tuple | float = 0.0
    delay: int = 0

    def __post_init__(self):
        positive_int("sensor.delay", self.delay, minimum=0)
        s = np.atleast_1d(np.asarray(self.noise_std, dtype=float))
        if not np.all(np.isfinite(s)) or np.any(s < 0):
            fail("sensor.noise_std", self.noise_std, "must be finite and >= 0", "give non-negative standard deviations")

    def std_vector(self, nx: int) -> np.ndarray:
        s = np.atleast_1d(np.asarray(self.noise_std, dtype=float))
        return np.full(nx, float(s[0])) if s.size == 1 else as_vector("sensor.noise_std", s, nx)
