"""Synthetic jet actuator arrays, Chapter 5, (5.2): the plant receives the virtual deflection

    u_i = theta2_i* - theta1_i* / v_i          (v_i > 0: array i's voltage, the controller's output)

with the arrays' *true* parameters. A voltage v_i <= 0 has no physical meaning; the model is
evaluated at max(v_i, v_floor) so a bad command shows as a huge negative deflection (and the
run's divergence check), never a division by zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_vector, positive, positive_vector
from .base import Actuator


@njit(cache=True)
def act(u, p, v):
    m = int(p[0])
    floor = p[1]
    for i in range(m):
        v[i] = p[2 + m + i] - p[2 + i] / max(u[i], floor)


@dataclass(frozen=True)
class SjaArrays(Actuator):
    """m SJA arrays with true parameters ``theta1`` [volt deg] and ``theta2`` [deg] (Table 1)."""

    theta1: tuple = (32.9, 29.8, 26.7, 24.0, 20.5, 17.8)
    theta2: tuple = (14.7, 13.8, 12.8, 11.7, 10.0, 9.5)
    v_floor: float = 1e-6
    act = staticmethod(act)

    def __post_init__(self):
        positive_vector("theta1", self.theta1)
        positive_vector("theta2", self.theta2, len(self.theta1))
        positive("v_floor", self.v_floor)

    def pack(self) -> np.ndarray:
        t1 = as_vector("theta1", self.theta1)
        return np.concatenate([[t1.size, self.v_floor], t1, as_vector("theta2", self.theta2)])

    def deflection(self, v) -> np.ndarray:
        """u = theta2 - theta1 / v on arrays of voltages (..., m)."""
        return np.asarray(self.theta2) - np.asarray(self.theta1) / np.maximum(np.asarray(v, float), self.v_floor)
