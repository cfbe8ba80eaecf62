"""Baseline for unknown control direction: adaptive control with a Nussbaum gain (Nussbaum 1983).

Per channel j, on the same surface as :mod:`.srsmc` (sigma_j = c_j e_j, plus d_j edot_j for
``order`` 2):

    u_j = N(k_j) rho_j sigma_j,    N(k) = k^2 cos(k),    kdot_j = gamma_j sigma_j^2

k grows while sigma is large until N(k) has the sign (and size) that stabilises; that growth is
the price (large transients, a long search after a sign flip). The gains advance with the
engine's period; controller state: k (n).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .surface import SurfaceLaw, surface


@njit(cache=True)
def init(t, y, r, c, z):
    n = int(c[0])
    for j in range(n):
        z[j] = c[2 + 4 * n + j]


@njit(cache=True)
def step(t, Ts, y, r, c, z, u, znew):
    n, order = int(c[0]), int(c[1])
    for j in range(n):
        s = surface(y, r, c[2 + j], c[2 + n + j], j, n, order)
        k = z[j]
        u[j] = k * k * math.cos(k) * c[2 + 2 * n + j] * s
        znew[j] = k + Ts * c[2 + 3 * n + j] * s * s


@dataclass(frozen=True)
class Nussbaum(SurfaceLaw):
    rho: tuple = (1.0,)
    gamma: tuple = (1.0,)
    k0: tuple = (0.0,)
    init = staticmethod(init)
    step = staticmethod(step)

    def __post_init__(self):
        self.check("rho", "gamma", free=("k0",))

    @property
    def state_names(self) -> tuple:
        return tuple(f"k{j}" for j in range(self.n))

    def pack(self) -> np.ndarray:
        return self.pack_fields("rho", "gamma", "k0")
