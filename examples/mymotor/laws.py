"""Super-twisting tracking law on sigma = edot + lam e, from a nominal input gain b0 = Kt / J only.

    u = (-k1 sqrt|sigma| sign(sigma) + v) / b0,    v' = -k2 sign(sigma)     (Levant 1993)
"""
import math
from dataclasses import dataclass

import numpy as np

import robustctl as rc


@dataclass(frozen=True)
class SuperTwisting(rc.Controller):
    lam: float = 20.0      # surface slope [1/s]
    k1: float = 30.0       # gain of the square-root term [rad^0.5 / s^1.5]
    k2: float = 300.0      # gain of the integrated sign term [rad / s^3]
    b0: float = 5.0        # nominal Kt / J [rad / (s^2 A)]
    state_names = ("v",)
    nu, ny, nr = 1, 2, 2

    @staticmethod
    def step(t, Ts, y, r, c, z, u, znew):
        s = (y[1] - r[1]) + c.lam * (y[0] - r[0])
        u[0] = (-c.k1 * math.sqrt(abs(s)) * np.sign(s) + z[0]) / c.b0
        znew[0] = z[0] - Ts * c.k2 * np.sign(s)
