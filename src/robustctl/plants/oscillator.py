"""Variable-structure example, Section 2.2.3, (2.65): xddot = -u x (state [x, xdot])."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from .base import Plant


@njit(cache=True)
def deriv(t, x, u, d, p, dx):
    dx[0] = x[1] + d[0]
    dx[1] = -u[0] * x[0] + d[1]     # (2.65)


@dataclass(frozen=True)
class ParametricOscillator(Plant):
    deriv = staticmethod(deriv)
    state_names: ClassVar[tuple] = ("x", "xdot")
    input_names: ClassVar[tuple] = ("u",)

    def pack(self) -> np.ndarray:
        return np.zeros(1)
