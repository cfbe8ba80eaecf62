"""Synthetic jet actuator arrays, Chapter 5, (5.2): the plant receives the virtual deflection

    u_i = theta2_i* - theta1_i* / v_i          (v_i > 0: array i's voltage, the controller's output)

with the arrays' *true* parameters. A voltage v_i <= 0 has no physical meaning; the model is
evaluated at max(v_i, v_floor) so a bad command shows as a huge negative deflection (and the
run's divergence check), never a division by zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import positive, positive_vector
from ..component import Vec
from .base import Actuator


def act(u, p, v):
    m = p.theta1.shape[0]
    floor = p.v_floor
    for i in range(m):
        v[i] = p.theta2[i] - p.theta1[i] / max(u[i], floor)


@dataclass(frozen=True)
class SjaArrays(Actuator):
    """m SJA arrays with true parameters ``theta1`` [volt deg] and ``theta2`` [deg] (Table 1)."""

    theta1: Vec[None] = (32.9, 29.8, 26.7, 24.0, 20.5, 17.8)
    theta2: Vec["n"] = (14.7, 13.8, 12.8, 11.7, 10.0, 9.5)
    v_floor: float = 1e-6
    act = staticmethod(act)

    def __post_init__(self):
        positive_vector("theta1", self.theta1)
        positive_vector("theta2", self.theta2, len(self.theta1))
        positive("v_floor", self.v_floor)

    @property
    def n(self) -> int:
        """Number of arrays m (one voltage command each)."""
        return int(np.asarray(self.theta1, dtype=float).size)

    def deflection(self, v) -> np.ndarray:
        """u = theta2 - theta1 / v on arrays of voltages (..., m)."""
        return np.asarray(self.theta2) - np.asarray(self.theta1) / np.maximum(np.asarray(v, float), self.v_floor)
