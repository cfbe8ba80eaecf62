"""First-order sliding mode for second-order plants, Sections 2.2.3-2.2.4.

sigma = s1 e1 + e2 with e = y - r (r = 0 without a reference), and

    u = -s1 e2 - k sw(sigma)          sw = sgn (2.71)  or  sat(sigma / eps) (2.66, corrected)

With s1 = 1 this is the law of (2.69)-(2.70); reaching time with |d| <= d1 < k is at most
|sigma(0)| / (k - d1), after which e1 decays as exp(-s1 t) (2.87).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import choice, positive
from .base import Controller

SWITCHING = ("sign", "sat")


@njit(inline="always", cache=True)
def switch(s, eps, kind):
    if kind == 0:
        return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    w = s / eps
    return min(1.0, max(-1.0, w))


@njit(cache=True)
def step(t, Ts, y, r, c, z, u, znew):
    s1, k, eps, kind = c[0], c[1], c[2], int(c[3])
    e1 = y[0] - (r[0] if r.shape[0] > 0 else 0.0)
    e2 = y[1] - (r[1] if r.shape[0] > 1 else 0.0)
    sigma = s1 * e1 + e2
    u[0] = -s1 * e2 - k * switch(sigma, eps, kind)


@dataclass(frozen=True)
class SlidingMode(Controller):
    s1: float = 1.0
    k: float = 1.0
    switching: str = "sign"
    eps: float = 0.1
    step = staticmethod(step)

    def __post_init__(self):
        positive("s1", self.s1)
        positive("k", self.k)
        positive("eps", self.eps)
        choice("switching", self.switching, SWITCHING)

    @property
    def nu(self) -> int:
        return 1

    def sigma(self, x: np.ndarray) -> np.ndarray:
        return self.s1 * x[..., 0] + x[..., 1]

    def pack(self) -> np.ndarray:
        return np.array([self.s1, self.k, self.eps, float(SWITCHING.index(self.switching))])
