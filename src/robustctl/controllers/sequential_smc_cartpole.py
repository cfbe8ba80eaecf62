"""Sequential sliding-mode control of the cart-pole, Chapter 3, (3.26)-(3.31).

Built from the nominal cart-pole only (its f11, b11, f22, b22):

    sigma   = zdot + k2 tanh(z)                            (3.27)
    theta1* = -k tanh(sigma)                               (3.26)  fictitious control, abs <= k
    s       = thetadot + theta - theta1*                   (3.28)  (the text lost the first dot)
    h       = k f11 + k k2 zdot sech^2(z)
    gamma   = b22 + k b11 sech^2(sigma)                    (3.30)
    u1      = -(f22 + thetadot + h sech^2(sigma) + M1 sgn(s)) / gamma       (3.29)
    u       = delta if abs(gamma) < abs(delta) else u1     (3.31)  singularity guard

so that sdot = -M1 sgn(s) on the nominal plant. This is :class:`.sequential_smc.SequentialSMC`
instantiated with x2*(x1) = theta1*(z, zdot) and lambda = 1 (a test checks they agree).
Controller state: ``guard_count``, the number of periods the guard (3.31) was active.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._validate import finite, positive
from ..plants.cartpole import CartPoleParams, terms
from .base import Controller
from .rise import sgn


def init(t, y, r, c, z):
    z[0] = 0.0


def step(t, Ts, y, r, c, z, u, znew):
    q = c.nominal
    M, m, l, g, k, k2, M1, delta = q.M, q.m, q.l, q.g, c.k, c.k2, c.M1, c.delta
    zz, zd, th, thd = y[0], y[1], y[2], y[3]
    w = np.empty(4)
    terms(th, thd, M, m, l, g, w)
    sigma = zd + k2 * math.tanh(zz)
    sech2s = 1.0 / math.cosh(sigma) ** 2
    s = thd + th + k * math.tanh(sigma)
    h = k * w[0] + k * k2 * zd / math.cosh(zz) ** 2
    gamma = w[3] + k * w[1] * sech2s
    if abs(gamma) < abs(delta):
        u[0] = delta
        znew[0] = z[0] + 1.0
    else:
        u[0] = -(w[2] + thd + h * sech2s + M1 * sgn(s)) / gamma
        znew[0] = z[0]


@dataclass(frozen=True)
class SequentialSmcCartPole(Controller):
    """Law (3.29) with guard (3.31) on the nominal cart-pole ``nominal`` (Chapter 3 gains by default)."""

    nominal: CartPoleParams = CartPoleParams()
    k: float = 5 * math.pi / 180
    k2: float = 0.21
    M1: float = 0.1
    delta: float = 1e-3
    init = staticmethod(init)
    step = staticmethod(step)
    state_names: ClassVar[tuple] = ("guard_count",)

    def __post_init__(self):
        for f in ("k", "k2", "M1"):
            positive(f, getattr(self, f))
        finite("delta", self.delta)

    @property
    def nu(self) -> int:
        return 1

    @property
    def ny(self) -> int:
        return 4

    # analysis helpers (NumPy, on arrays of states [..., 4])
    def theta_star(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        return -self.k * np.tanh(x[..., 1] + self.k2 * np.tanh(x[..., 0]))

    def s(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        return x[..., 3] + x[..., 2] - self.theta_star(x)
