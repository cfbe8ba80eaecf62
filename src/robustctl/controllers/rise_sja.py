"""RISE with a robust SJA inverse for the aircraft, Chapter 5, (5.4)-(5.5), (5.16), (5.25), (5.26).

Errors e = x - xm (5.7) against the reference model (the engine's reference). The law:

    mu0 = -(ks + I) e(t) + (ks + I) e(0) - integral_0^t alpha (ks + I) e dtau      (5.25), sign of e(0) corrected
    mu1 = integral_0^t beta sgn(e) dtau                                             (5.26)
    u_d = pinv(Omega_hat) (mu0 - mu1)                                               (5.16)

and the voltages through the robust inverse with the best guesses theta1_hat, theta2_hat:

    u_d,i <- theta2_hat_i - delta   if u_d,i >= theta2_hat_i - delta                 (5.5)  (the cap; counted)
    v_i    = theta1_hat_i / (theta2_hat_i - u_d,i)                                   (5.4)

``mu0_sign = "as-printed"`` uses -(ks + I) e(0) (the text's sign; NOTES.md). ``inverse = "linear"``
is the baseline without the robust inverse: v_i = v0_i + (u_d,i) theta1_hat_i / theta2_hat_i^2 (the
inverse linearised at u = 0, v0 = theta1_hat / theta2_hat), floored at ``v_min``.
Controller state: [integral alpha (ks + I) e (n), integral beta sgn(e) (n), e(0) (n), cap count].
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .._validate import as_matrix, fail, positive, positive_vector
from ..component import Vec, derived
from .base import Controller
from .rise import sgn


class Mu0Sign(IntEnum):
    """Sign of the e(0) term of mu0 (5.25): ``corrected`` +(ks + I) e(0), ``as-printed`` -(ks + I) e(0)."""
    CORRECTED = 0
    AS_PRINTED = 1


class Inverse(IntEnum):
    """``robust``: the SJA inverse (5.4)-(5.5); ``linear``: the inverse linearised at u = 0 (baseline)."""
    ROBUST = 0
    LINEAR = 1


MU0_SIGN = tuple(m.name.lower().replace("_", "-") for m in Mu0Sign)     # ("corrected", "as-printed")
INVERSE = tuple(m.name.lower() for m in Inverse)                        # ("robust", "linear")


def init(t, y, r, c, z):
    n = c.ks.shape[0]
    for j in range(n):
        z[j] = 0.0
        z[n + j] = 0.0
        z[2 * n + j] = y[j] - r[j]
    z[3 * n] = 0.0


def step(t, Ts, y, r, c, z, u, znew):
    n, m, delta, vmin = c.ks.shape[0], c.theta1_hat.shape[0], c.delta, c.v_min
    s0 = 1.0 if c.mu0_sign == Mu0Sign.CORRECTED else -1.0
    alpha = c.alpha
    ks, beta = c.ks, c.beta
    t1, t2 = c.theta1_hat, c.theta2_hat
    P = c.Omega_pinv                                   # pinv(Omega_hat), (m, n)
    mu = np.empty(n)
    for j in range(n):
        e = y[j] - r[j]
        g = ks[j] + 1.0
        mu[j] = -g * e + s0 * g * z[2 * n + j] - z[j] - z[n + j]        # mu0 - mu1
        znew[j] = z[j] + Ts * alpha * g * e
        znew[n + j] = z[n + j] + Ts * beta[j] * sgn(e)
        znew[2 * n + j] = z[2 * n + j]
    caps = 0.0
    for i in range(m):
        ud = 0.0
        for j in range(n):
            ud += P[i, j] * mu[j]
        if c.inverse == Inverse.LINEAR:
            v = t1[i] / t2[i] + ud * t1[i] / (t2[i] * t2[i])
            if v < vmin:
                v = vmin
                caps += 1.0
        else:
            if ud >= t2[i] - delta:
                ud = t2[i] - delta
                caps += 1.0
            v = t1[i] / (t2[i] - ud)
        u[i] = v
    znew[3 * n] = z[3 * n] + caps


@dataclass(frozen=True)
class RiseSja(Controller):
    """RISE + robust inverse built from Omega_hat (n x m, the nominal B) and the best guesses."""

    Omega_hat: tuple
    alpha: float = 0.3
    beta: Vec["n"] = (3.3, 0.3, 0.8)
    ks: Vec["n"] = (0.10, 0.15, 2.3)
    theta1_hat: Vec["m"] = (16.5, 15.9, 14.5, 13.4, 12.1, 11.9)
    theta2_hat: Vec["m"] = (9.1, 8.3, 7.2, 6.8, 6.5, 5.6)
    delta: float = 1e-3
    mu0_sign: Mu0Sign = Mu0Sign.CORRECTED
    inverse: Inverse = Inverse.ROBUST
    v_min: float = 0.1
    init = staticmethod(init)
    step = staticmethod(step)

    def __post_init__(self):
        Om = as_matrix("Omega_hat", self.Omega_hat)
        n, m = Om.shape
        positive("alpha", self.alpha)
        positive_vector("beta", self.beta, n)
        positive_vector("ks", self.ks, n, strict=False)
        positive_vector("theta1_hat", self.theta1_hat, m)
        positive_vector("theta2_hat", self.theta2_hat, m)
        positive("delta", self.delta)
        positive("v_min", self.v_min)
        if np.linalg.matrix_rank(Om) < n:
            fail("Omega_hat", self.Omega_hat, f"has rank {np.linalg.matrix_rank(Om)} < {n}",
                 "give an estimate with full row rank so pinv(Omega_hat) is a right inverse")

    @property
    def shape(self):
        return as_matrix("Omega_hat", self.Omega_hat).shape

    @property
    def n(self) -> int:
        """Number of rate channels (rows of Omega_hat)."""
        return self.shape[0]

    @property
    def m(self) -> int:
        """Number of SJA arrays (columns of Omega_hat)."""
        return self.shape[1]

    @derived
    def Omega_pinv(self) -> np.ndarray:
        """pinv(Omega_hat), (m, n): the right inverse of (5.16)."""
        return np.linalg.pinv(as_matrix("Omega_hat", self.Omega_hat))

    @property
    def nu(self) -> int:
        return self.shape[1]

    @property
    def ny(self) -> int:
        return self.shape[0]

    @property
    def nr(self) -> int:
        return self.shape[0]

    @property
    def state_names(self) -> tuple:
        n = self.shape[0]
        return tuple([f"I_e{j}" for j in range(n)] + [f"mu1_{j}" for j in range(n)] + [f"e0_{j}" for j in range(n)]
                     + ["cap_count"])
