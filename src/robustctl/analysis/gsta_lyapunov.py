"""Moreno's quadratic Lyapunov function for the generalized super-twisting algorithm, and its time bound.

The sliding variable under :class:`~robustctl.controllers.generalized_super_twisting.GeneralizedSuperTwisting`
with a matched perturbation d(t), |d'| <= L, and a state-dependent one rho1, |rho1| <= delta |s|:

    s'  = -k1 phi1(s) + x2 + rho1,      x2' = -k2 phi2(s) + d'(t)           (x2 = v + d)
    phi1 = mu1 |s|^(1/2) sgn s + mu2 s,  phi2 = phi1' phi1

Moreno (2009) takes zeta = (phi1(s), x2): along trajectories zeta' = phi1'(s) A(theta) zeta with

    A(theta) = [[-k1 + theta1, 1], [-k2 + theta2, 0]],   theta1 = rho1 / phi1,  theta2 = d' / phi2,

|theta1| <= delta / mu2 (|s| <= |phi1| / mu2) and |theta2| <= 2 L / mu1^2 (|phi2| >= mu1^2 / 2). A
matrix P > 0 with A^T P + P A <= -q I at the four corners of the box of theta (the expression is
affine in theta) gives V = zeta^T P zeta with, since phi1' = mu1 / (2 |s|^(1/2)) + mu2 and
|s|^(1/2) <= |zeta| / mu1,

    V' <= -phi1' q |zeta|^2 <= -gamma1 V^(1/2) - gamma2 V,
    gamma1 = mu1^2 q / (2 lambda_max(P)^(1/2)),   gamma2 = mu2 q / lambda_max(P),

so (s, x2) reach 0 no later than

    T = (2 / gamma2) ln(1 + gamma2 V(0)^(1/2) / gamma1)      (mu2 > 0),     2 V(0)^(1/2) / gamma1   (mu2 = 0).

The bound is derived here from the equations above (the papers' text was not consulted); P is found
by a search that minimises T from the given initial state (T does not change when P is scaled).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_lyapunov
from scipy.optimize import minimize

from .._validate import positive


@dataclass(frozen=True)
class GSTALyapunov:
    """The generalized super-twisting Lyapunov test (:func:`gsta_lyapunov`).

    Parameters
    ----------
    k1, k2, mu1, mu2, L, delta : float
        The gains, weights and perturbation bounds checked.
    corners : numpy.ndarray
        The four matrices A(theta) at the corners of the perturbation box, shape (4, 2, 2).
    P : numpy.ndarray or None
        A Lyapunov matrix for every corner (None when the search found none).
    q : float
        ``min over the corners of lambda_min(-(A^T P + P A))`` (> 0 with a valid P).
    """

    k1: float
    k2: float
    mu1: float
    mu2: float
    L: float
    delta: float
    corners: np.ndarray
    P: np.ndarray | None
    q: float

    @property
    def lyapunov(self) -> bool:
        """A common quadratic Lyapunov function was found."""
        return self.P is not None

    def rates(self, P=None) -> tuple[float, float]:
        """(gamma1, gamma2) of ``V' <= -gamma1 V^(1/2) - gamma2 V`` for ``P`` (default: the one found)."""
        P = self.P if P is None else P
        q = _rate(P, self.corners)
        lmax = np.linalg.eigvalsh(P)[-1]
        return self.mu1 ** 2 * q / (2.0 * np.sqrt(lmax)), self.mu2 * q / lmax

    def zeta(self, s0: float, x20: float) -> np.ndarray:
        """zeta = (phi1(s0), x20)."""
        return np.array([self.mu1 * np.sqrt(abs(s0)) * np.sign(s0) + self.mu2 * s0, x20])

    def convergence_time(self, s0: float, x20: float) -> float:
        """Upper bound on the time for (s, x2) to reach 0 from (s0, x20) [s]; inf without a Lyapunov function.

        P is searched again to make the bound from this initial state the smallest.
        """
        if self.P is None:
            return np.inf
        zeta = self.zeta(s0, x20)

        def bound(P):
            if np.linalg.eigvalsh(P)[0] <= 0 or _rate(P, self.corners) <= 0:
                return np.inf
            g1, g2 = self.rates(P)
            w0 = np.sqrt(zeta @ P @ zeta)
            return 2.0 * w0 / g1 if g2 == 0 else 2.0 / g2 * np.log1p(g2 * w0 / g1)

        best = minimize(lambda p: min(bound(_sym(p)), 1e300), _vec(self.P), method="Nelder-Mead",
                        options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 2000})
        return float(min(bound(self.P), bound(_sym(best.x))))


def _sym(p):
    return np.array([[p[0], p[1]], [p[1], p[2]]])


def _vec(P):
    return np.array([P[0, 0], P[0, 1], P[1, 1]])


def _rate(P, corners):
    return min(np.linalg.eigvalsh(-(A.T @ P + P @ A))[0] for A in corners)


def gsta_lyapunov(k1: float, k2: float, mu1: float, mu2: float, L: float, delta: float = 0.0) -> GSTALyapunov:
    """Moreno's quadratic Lyapunov function for the generalized super-twisting algorithm.

    Parameters
    ----------
    k1 : float
        Gain of phi1 [1/s]; > 0.
    k2 : float
        Gain of phi2 [1/s^2]; > 0.
    mu1 : float
        Weight of the square-root term [units of s^(1/2)]; > 0.
    mu2 : float
        Weight of the linear term [-]; >= 0 (> 0 when ``delta > 0``).
    L : float
        Bound on ``|d'|`` [units of s / s^2]; >= 0.
    delta : float
        Bound of the state-dependent perturbation ``|rho1| <= delta |s|`` in ``s'`` [1/s]; >= 0.

    Returns
    -------
    GSTALyapunov
        The corners ``A(theta)``, a common ``P`` (or None) with its rate ``q``, ``rates()`` (gamma1,
        gamma2) and ``convergence_time(s0, x20)``.

    Notes
    -----
    With ``zeta = (phi1(s), x2)``, ``zeta' = phi1'(s) A(theta) zeta``, ``A(theta) = [[-k1 + theta1, 1],
    [-k2 + theta2, 0]]``, ``|theta1| <= delta / mu2``, ``|theta2| <= 2 L / mu1^2``; a P with
    ``A^T P + P A <= -q I`` at the four corners gives ``V' <= -gamma1 V^(1/2) - gamma2 V`` and the time
    bound ``T = (2 / gamma2) ln(1 + gamma2 V0^(1/2) / gamma1)`` (``2 V0^(1/2) / gamma1`` for mu2 = 0),
    ``gamma1 = mu1^2 q / (2 lambda_max(P)^(1/2))``, ``gamma2 = mu2 q / lambda_max(P)``.

    References
    ----------
    Moreno (2009), "A linear framework for the robust stability analysis of a generalized super-twisting
    algorithm", CCE; Moreno & Osorio (2012), IEEE TAC 57(4).

    Examples
    --------
    >>> from robustctl.analysis.gsta_lyapunov import gsta_lyapunov
    >>> ck = gsta_lyapunov(k1=3.0, k2=4.0, mu1=1.0, mu2=1.0, L=1.0, delta=1.5)
    >>> ck.lyapunov, round(ck.convergence_time(8.0, 0.0), 1)        # the simulated loop: 1.9 s
    (True, 50.1)
    >>> gsta_lyapunov(3.0, 4.0, 1.0, 0.0, 1.0, delta=1.0).lyapunov      # a linear perturbation needs mu2 > 0
    False
    """
    k1, k2, mu1 = positive("k1", k1), positive("k2", k2), positive("mu1", mu1)
    mu2 = positive("mu2", mu2, strict=False)
    L, delta = positive("L", L, strict=False), positive("delta", delta, strict=False)
    t2 = 2.0 * L / mu1 ** 2
    if delta > 0 and mu2 == 0:
        corners = np.array([[[-k1, 1.0], [-k2, 0.0]]])
        return GSTALyapunov(k1, k2, mu1, mu2, L, delta, corners, None, 0.0)
    t1 = delta / mu2 if delta > 0 else 0.0
    corners = np.array([[[-k1 + a, 1.0], [-k2 + b, 0.0]] for a in (-t1, t1) for b in (-t2, t2)])
    A0 = np.array([[-k1, 1.0], [-k2, 0.0]])
    P0 = solve_continuous_lyapunov(A0.T, -np.eye(2))           # A0 is Hurwitz for k1, k2 > 0: the search's start

    def worst(p):
        P = _sym(p)
        lp = np.linalg.eigvalsh(P)
        if lp[0] <= 0:
            return 1e3 * (1.0 - lp[0] / lp[-1])
        return -_rate(P, corners) / lp[-1]

    best = minimize(worst, _vec(P0), method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 4000})
    P = _sym(best.x)
    q = _rate(P, corners) if np.linalg.eigvalsh(P)[0] > 0 else -np.inf
    if q <= 0:
        return GSTALyapunov(k1, k2, mu1, mu2, L, delta, corners, None, float(q))
    return GSTALyapunov(k1, k2, mu1, mu2, L, delta, corners, P, float(q))
