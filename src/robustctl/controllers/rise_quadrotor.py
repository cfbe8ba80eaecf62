"""RISE for the quadrotor with uncertain input gain, Chapter 4, law (4.16).

Uses only the nominal input matrix g_o(x) = diag(cos(theta) cos(phi)/m, l/Jx, l/Jy, l/Jz);
never f, d or Dg (Remark 5). Integrated form (Remark 8):

    g_o(x(t)) u(t) = g_o(x(0)) u(0) - (k1 + 1)(e2(t) - e2(0)) - integral_0^t [(k1 + 1) a2 e2 + beta sgn(e2)]

The integral advances with the engine's period Ts. Controller state as :mod:`.rise`.
Gain condition (4.19): beta > (zeta_Nd + zeta_Nddot / a2) / (1 - eps).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_vector, positive_vector
from ..component import Vec
from ..plants.quadrotor import QuadrotorParams, gain
from .base import Controller
from .rise import rise_channel, rise_init


@njit(inline="always")
def g_nominal(y, q, j):
    """Diagonal entry j of the nominal g_o(x); ``q`` a QuadrotorParams record."""
    return gain(y, q.m, q.Jx, q.Jy, q.Jz, q.l, j)


def init(t, y, r, c, z):
    gu0 = np.empty(4)
    for j in range(4):
        gu0[j] = g_nominal(y, c.nominal, j) * c.u0[j]
    rise_init(y, r, c.k1, c.beta, c.a1, c.a2, gu0, z)  # once per run: allocation is fine


def step(t, Ts, y, r, c, z, u, znew):
    for j in range(4):  # no allocation: this runs every period
        u[j] = rise_channel(Ts, y, r, c.k1, c.beta, c.a1, c.a2, z, znew, 4, j) / g_nominal(y, c.nominal, j)


@dataclass(frozen=True)
class RiseQuadrotor(Controller):
    """RISE law (4.16) built from the nominal quadrotor ``nominal`` (Section 4.5 gains by default)."""

    nominal: QuadrotorParams = QuadrotorParams()
    k1: Vec[4] = (1.0, 6.0, 3.0, 3.0)
    beta: Vec[4] = (1.0, 1.0, 1.0, 1.0)
    a1: Vec[4] = (1.0, 1.0, 1.0, 1.0)
    a2: Vec[4] = (1.0, 1.0, 1.0, 1.0)
    u0: Vec[4] = (0.0, 0.0, 0.0, 0.0)
    init = staticmethod(init)
    step = staticmethod(step)
    state_names = tuple([f"I_{s}" for s in ("z1", "phi", "theta", "psi")] +
                        [f"e2_0_{s}" for s in ("z1", "phi", "theta", "psi")] +
                        [f"gu0_{s}" for s in ("z1", "phi", "theta", "psi")])

    def __post_init__(self):
        for f in ("k1", "beta", "a1", "a2"):
            positive_vector(f, getattr(self, f), 4)
        as_vector("u0", self.u0, 4)

    @property
    def nu(self) -> int:
        return 4

    @property
    def ny(self) -> int:
        return 8

    @property
    def nr(self) -> int:
        return 8
