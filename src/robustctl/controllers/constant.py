"""Constant (open-loop) control u = value; with value 0 this is the uncontrolled plant."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_vector
from .base import Controller


@njit(cache=True)
def step(t, Ts, y, r, c, z, u, znew):
    for j in range(u.shape[0]):
        u[j] = c[j]


@dataclass(frozen=True)
class ConstantControl(Controller):
    value: tuple = (0.0,)
    step = staticmethod(step)

    def __post_init__(self):
        as_vector("value", self.value)

    @property
    def nu(self) -> int:
        return len(as_vector("value", self.value))

    def pack(self) -> np.ndarray:
        return as_vector("value", self.value)
