"""RISE (robust integral of the sign of the error), Section 2.2.5, (2.90), (2.98).

Plant class: n second-order channels qddot = f + B u + d with a constant nominal input
matrix B_o (identity for the Chapter 2 example). Errors (2.90):
e1 = q - q_d, e2 = e1dot + a1 e1, r = e2dot + a2 e2 (r is never needed).

Implemented in the integrated form of the notes (Remark 2), needing q and qdot only:

    B_o u(t) = B_o u0 - (k1 + 1)(e2(t) - e2(0)) - I(t),
    I_{k+1}  = I_k + Ts [ (k1 + 1) a2 e2_k + beta sgn(e2_k) ]

Controller state z = [I (n), e2(0) (n), B_o u0 (n)].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_matrix, as_vector, nonsingular, positive_vector
from ..component import Vec, derived, Mat
from .base import Controller


@njit(inline="always")
def sgn(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(inline="always")
def rise_init(y, r, k1, beta, a1, a2, gu0, z):
    """z = [I = 0, e2(0), g_o(x0) u0]; ``y`` = [q, qdot], ``r`` = [q_d, qd_d]."""
    n = k1.shape[0]
    for j in range(n):
        e1 = y[j] - r[j]
        z[j] = 0.0
        z[n + j] = (y[n + j] - r[n + j]) + a1[j] * e1
        z[2 * n + j] = gu0[j]


@njit(inline="always")
def rise_channel(Ts, y, r, k1, beta, a1, a2, z, znew, n, j):
    """Channel j: returns mu_j = (g_o u)_j from the integrated law and advances its integral by Ts."""
    e1 = y[j] - r[j]
    e2 = (y[n + j] - r[n + j]) + a1[j] * e1
    kp = k1[j] + 1.0
    znew[j] = z[j] + Ts * (kp * a2[j] * e2 + beta[j] * sgn(e2))
    znew[n + j] = z[n + j]
    znew[2 * n + j] = z[2 * n + j]
    return z[2 * n + j] - kp * (e2 - z[n + j]) - z[j]


def init(t, y, r, c, z):
    rise_init(y, r, c.k1, c.beta, c.a1, c.a2, c.gu0, z)


def step(t, Ts, y, r, c, z, u, znew):
    n = c.k1.shape[0]
    mu = np.empty(n)
    for j in range(n):
        mu[j] = rise_channel(Ts, y, r, c.k1, c.beta, c.a1, c.a2, z, znew, n, j)
    for j in range(n):
        acc = 0.0
        for l in range(n):
            acc += c.Binv[j, l] * mu[l]
        u[j] = acc


@dataclass(frozen=True)
class Rise(Controller):
    """RISE for n double-integrator channels with constant nominal input matrix ``B_nominal``.

    Gains (per channel): ``k1`` > 0, ``beta`` > 0 (sign gain), ``a1``, ``a2`` > 0; ``u0``
    is the control at t = 0. Gain condition (2.101): beta > zeta_Nd + zeta_Nddot / a2.
    """

    k1: Vec[None] = (1.0,)
    beta: Vec["n"] = (1.0,)
    a1: Vec["n"] = (1.0,)
    a2: Vec["n"] = (1.0,)
    B_nominal: tuple | None = None
    u0: tuple | None = None
    init = staticmethod(init)
    step = staticmethod(step)

    def __post_init__(self):
        n = len(as_vector("k1", self.k1))
        for f in ("k1", "beta", "a1", "a2"):
            positive_vector(f, getattr(self, f), n)
        if self.B_nominal is not None:
            nonsingular("B_nominal", as_matrix("B_nominal", self.B_nominal, (n, n)))
        if self.u0 is not None:
            as_vector("u0", self.u0, n)

    @property
    def n(self) -> int:
        return len(as_vector("k1", self.k1))

    @property
    def nu(self) -> int:
        return self.n

    @property
    def ny(self) -> int:
        return 2 * self.n

    @property
    def nr(self) -> int:
        return 2 * self.n

    @property
    def B(self) -> np.ndarray:
        return np.eye(self.n) if self.B_nominal is None else as_matrix("B_nominal", self.B_nominal, (self.n, self.n))

    @derived
    def gu0(self) -> np.ndarray:
        """B_o u0, the initial value of the integrated law."""
        return self.B @ (np.zeros(self.n) if self.u0 is None else as_vector("u0", self.u0, self.n))

    @derived
    def Binv(self) -> np.ndarray:
        return np.linalg.inv(self.B)

    @property
    def state_names(self):
        n = self.n
        return tuple([f"I{j}" for j in range(n)] + [f"e2_0_{j}" for j in range(n)] + [f"gu0_{j}" for j in range(n)])
