"""Self-reconfigurable sliding mode control for unknown control direction, Chapter 6, (6.20)-(6.21).

Per channel i (n channels; ``order`` 1: y = [q], r = [q_d]; order 2: y = [q, qdot], r = [q_d, qd_d]):

    sigma_i       = c_i e_i + d_i edot_i            (linear surface; order 1: sigma_i = c_i e_i)
    sigma_tilde_i = sigma_i + lambda_i integral_0^t sgn(sigma_i) dtau                   (6.21)
    u_i           = M0_i(x) sgn( sin( pi sigma_tilde_i / eps_i ) )                       (6.20)
    M0_i(x)       = M0_i + sum_k M0x_ik abs(y_k)     (constant unless M0x is given)

The manifolds sigma_tilde = k eps alternate between attracting for one sign of G b M0 and the
other, so the state slides on one of them whatever the (unknown) sign; then sigma_dot =
-lambda sgn(sigma) (6.28). Sufficient condition (6.23): abs(G b M0) > abs(G f) + lambda + delta
(see :mod:`robustctl.analysis.srsmc_condition`). The integral advances with the engine's
period; controller state: the integrals (n).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import as_matrix, fail
from ..component import Vec, derived
from .rise import sgn
from .surface import SurfaceLaw, surface


def init(t, y, r, p, z):
    for j in range(p.n):
        z[j] = 0.0


def step(t, Ts, y, r, p, z, u, znew):
    n, order, ny = p.n, p.order, p.M0x_gain.shape[1]
    for j in range(n):
        sig = surface(y, r, p.c[j], p.d[j], j, n, order)
        M0 = p.M0[j]
        for k in range(ny):
            M0 += p.M0x_gain[j, k] * abs(y[k])
        st = sig + p.lam[j] * z[j]
        u[j] = M0 * sgn(math.sin(math.pi * st / p.eps[j]))
        znew[j] = z[j] + Ts * sgn(sig)


@dataclass(frozen=True)
class SelfReconfiguringSMC(SurfaceLaw):
    """SR-SMC with per-channel ``c``, ``d`` (surface), ``M0``, ``lam`` (lambda), ``eps``."""

    M0: Vec["n"] = (1.0,)
    lam: Vec["n"] = (0.1,)
    eps: Vec["n"] = (0.01,)
    M0x: tuple | None = None           # (n, ny) gains on abs(y) in M0(x)
    init = staticmethod(init)
    step = staticmethod(step)

    def __post_init__(self):
        self.check("M0", "lam", "eps")
        if self.M0x is not None:
            m = as_matrix("M0x", self.M0x, (self.n, None))
            if np.any(m < 0):
                fail("M0x", self.M0x, "has negative entries", "M0(x) = M0 + M0x abs(y) needs M0x >= 0")

    @property
    def state_names(self) -> tuple:
        return tuple(f"I_sgn_sigma{j}" for j in range(self.n))

    @derived
    def M0x_gain(self) -> np.ndarray:
        """The (n, ny) gains on abs(y) in M0(x) (zeros without ``M0x``)."""
        return np.zeros((self.n, self.ny)) if self.M0x is None else as_matrix("M0x", self.M0x, (self.n, self.ny))
