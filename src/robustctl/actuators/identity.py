"""The ideal actuator: the plant receives the (limited) command unchanged."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import Actuator


@njit(cache=True)
def act(u, p, v):
    for j in range(u.shape[0]):
        v[j] = u[j]


@dataclass(frozen=True)
class Identity(Actuator):
    act = staticmethod(act)

    def pack(self) -> np.ndarray:
        return np.zeros(1)
