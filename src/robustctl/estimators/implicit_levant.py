"""Implicit (backward-Euler) first-order Levant differentiator, solved in closed form.

Levant's first-order differentiator (the super-twisting algorithm on the error sigma0 = z0 - f),

    z0' = -lam1 L^(1/2) |z0 - f|^(1/2) sgn(z0 - f) + z1,      z1' = -lam0 L sgn(z0 - f),

discretised by the implicit Euler method with the measurement of the new sample, f_k (h: the period
from the last sample to this one):

    z0_k = z0_{k-1} + h (-lam1 L^(1/2) |e_k|^(1/2) sgn(e_k) + z1_k),   z1_k = z1_{k-1} - h lam0 L lambda_k,
    e_k = z0_k - f_k,   lambda_k in Sgn(e_k).

With a = z0_{k-1} + h z1_{k-1} - f_k this is the implicit super-twisting step of
:func:`robustctl.controllers.implicit_super_twisting.implicit_sta_s` with k1 = lam1 L^(1/2), k2 = lam0 L:
e_k = 0 if |a| <= h^2 lam0 L (then z1_k = z1_{k-1} - a / h), else the root of a quadratic in |e_k|^(1/2).
Inside that band z0 equals the sample and z1 its backward difference, so for a noise-free f with
|f''| <= L the errors are |z0 - f| = O(h^2) (0 inside the band) and |z1 - f'| = O(h) (at most L h / 2
inside the band), without the chattering of the explicit form (which switches z1 by h lam0 L every sample); with
measurement noise of magnitude eps the errors are O(eps) and O(eps^(1/2)) as for Levant's.
(Mojallizadeh, Brogliato & Acary 2021 study this discretisation; implemented here from the equations
above, the paper's text not consulted.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .._validate import positive, positive_vector
from ..component import Vec
from ..controllers.implicit_super_twisting import implicit_sta_lambda, implicit_sta_s
from .base import Estimator


def start(t, y, c, zeta):
    n = c.n
    for j in range(n):
        zeta[2 * j] = y[j]
        zeta[2 * j + 1] = 0.0
    zeta[2 * n] = 0.0                                     # h: no step taken yet


def corrected_z0(j, y, c, zeta):
    """Channel j's z0 after the implicit step to the new sample ``y`` (the last one before any step)."""
    n = c.n
    h, z0 = zeta[2 * n], zeta[2 * j]
    if h > 0.0:
        a = z0 + h * zeta[2 * j + 1] - y[j]
        z0 = y[j] + implicit_sta_s(a, h, c.lam1 * math.sqrt(c.L[j]), c.lam0 * c.L[j])
    return z0


def corrected_z1(j, y, c, zeta):
    """Channel j's z1 after the implicit step to the new sample ``y`` (the last one before any step)."""
    n = c.n
    h, z1 = zeta[2 * n], zeta[2 * j + 1]
    if h > 0.0:
        k2 = c.lam0 * c.L[j]
        a = zeta[2 * j] + h * z1 - y[j]
        z1 = z1 - h * k2 * implicit_sta_lambda(a, h, c.lam1 * math.sqrt(c.L[j]), k2)
    return z1


def estimate(t, y, c, zeta, yhat):
    n = c.n
    for j in range(n):
        yhat[j] = corrected_z0(j, y, c, zeta)
        if n + j < yhat.shape[0]:
            yhat[n + j] = corrected_z1(j, y, c, zeta)


def update(t, Ts, y, u, c, zeta, znew):
    n = c.n
    for j in range(n):
        z0, z1 = corrected_z0(j, y, c, zeta), corrected_z1(j, y, c, zeta)
        znew[2 * j] = z0
        znew[2 * j + 1] = z1
    znew[2 * n] = Ts                                      # the period to the next sample


@dataclass(frozen=True)
class ImplicitLevantDifferentiator(Estimator):
    """Implicit-Euler first-order Levant differentiator, per channel, of the measured positions.

    Reads y[0:n] (the positions) and hands the law ``yhat = [z0, z1]`` (estimates of q and q', n each),
    each corrected with the measurement of this sample. State: ``[z0, z1]`` per channel (the estimates at
    the last sample) and ``h``, the engine's period from that sample to this one (0 before the first
    step; the estimate at the first sample is ``[y_0, 0]``).

    Parameters
    ----------
    n : int
        Number of channels.
    L : Vec["n"]
        Bound on ``|q''|`` [units of q / s^2]; > 0.
    lam0 : float
        Gain of the sign term, ``k2 = lam0 L`` [-] (Levant's 1.1); > 0.
    lam1 : float
        Gain of the square-root term, ``k1 = lam1 L^(1/2)`` [-] (Levant's 1.5); > 0.

    Notes
    -----
    With ``a = z0_{k-1} + h z1_{k-1} - y_k`` and the implicit super-twisting step
    (:func:`~robustctl.controllers.implicit_super_twisting.implicit_sta_s`) of gains
    ``k1 = lam1 L^(1/2)``, ``k2 = lam0 L``: ``z0_k = y_k + e``, ``e = a - h k1 |e|^(1/2) sgn(e) - h^2 k2
    lambda``, ``z1_k = z1_{k-1} - h k2 lambda``, ``lambda in Sgn(e)``. For ``|q''| <= L`` without noise
    ``|z0 - q| = O(h^2)`` and ``|z1 - q'| = O(h)`` with no numerical chattering; with noise eps,
    ``O(eps^(1/2))`` for z1.

    References
    ----------
    Levant (1998), "Robust exact differentiation via sliding mode technique", Automatica 34(3);
    Mojallizadeh, Brogliato & Acary (2021), "Discrete-time differentiators: design and comparative
    analysis", Int. J. Robust Nonlinear Control; Brogliato, Polyakov & Efimov (2020), IEEE TAC 65(8).

    Examples
    --------
    >>> from robustctl.estimators.implicit_levant import ImplicitLevantDifferentiator
    >>> est = ImplicitLevantDifferentiator(n=1, L=4.0)
    >>> est.n_out, est.state_names, est.differentiation_order
    (2, ('z0_0', 'z1_0', 'h'), 1)
    """

    L: Vec["n"] = 1.0
    lam0: float = 1.1
    lam1: float = 1.5
    start = staticmethod(start)
    estimate = staticmethod(estimate)
    update = staticmethod(update)

    def __post_init__(self):
        n = self.check_channels()
        positive_vector("L", self.L, n)
        positive("lam0", self.lam0)
        positive("lam1", self.lam1)

    @property
    def state_names(self):
        return tuple(f"z{i}_{j}" for j in range(self.n) for i in range(2)) + ("h",)

    def out_lengths(self) -> tuple[int, ...]:
        """[z0] or [z0, z1]: n or 2n values."""
        return (self.n, 2 * self.n)

    @property
    def differentiation_order(self) -> int:
        """1: the differentiator assumes ``|q''| <= L``."""
        return 1
