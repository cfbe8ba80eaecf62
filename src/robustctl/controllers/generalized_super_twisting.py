"""Generalized super-twisting algorithm (Moreno 2009; Castillo, Fridman & Moreno 2018), per channel.

The super-twisting algorithm with a linear term added to the square root, on the linear surface
sigma = ed + lam e through the nominal model of :mod:`.smc_channels`:

    sigma' = -k1 phi1(sigma) + v (+ d),      v' = -k2 phi2(sigma)
    phi1(s) = mu1 |s|^(1/2) sgn(s) + mu2 s
    phi2(s) = phi1'(s) phi1(s) = (mu1^2 / 2) sgn(s) + (3/2) mu1 mu2 |s|^(1/2) sgn(s) + mu2^2 s

(Moreno 2009, the algorithm (1)-(2)). With mu2 = 0 it is the super-twisting algorithm with the gains
(k1 mu1, k2 mu1^2 / 2); with mu2 > 0 the linear terms dominate far from sigma = 0, so perturbations
that grow linearly in sigma are rejected globally and the convergence from large sigma is
exponential-fast (:func:`robustctl.analysis.gsta_lyapunov.gsta_lyapunov` states the quadratic
Lyapunov function and its convergence-time bound). v advances with the engine's period Ts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import positive_vector
from ..component import Vec
from .smc_channels import NominalChannels, invert_nominal, nominal_drift, ref_entry
from .smc_surfaces import sgn


def step(t, Ts, y, r, c, z, u, znew):
    n = c.n
    mu = np.empty(n)
    for j in range(n):
        e = y[j] - ref_entry(r, j)
        ed = y[n + j] - ref_entry(r, n + j)
        s = ed + c.lam[j] * e
        sg = sgn(s)
        sq = math.sqrt(abs(s))
        m1, m2 = c.mu1[j], c.mu2[j]
        phi1 = m1 * sq * sg + m2 * s
        phi2 = (0.5 * m1 * m1) * sg + (1.5 * m1 * m2) * sq * sg + (m2 * m2) * s
        # written as ComposedSMC writes its linear super-twisting, so that mu2 = 0, mu1 = 1 is the same number
        mu[j] = ref_entry(r, 2 * n + j) + (-c.lam[j] * ed + (-c.k1[j] * phi1 + z[j])) - nominal_drift(c, y, j, n)
        znew[j] = z[j] - Ts * c.k2[j] * phi2
    invert_nominal(c, mu, u, n)


@dataclass(frozen=True)
class GeneralizedSuperTwisting(NominalChannels):
    """Generalized super-twisting (Moreno 2009) per channel on the linear surface ``sigma = ed + lam e``.

    The plant class, the nominal model (``A_q``, ``A_v``, ``B_nominal``), ``y = [q, q']`` and the
    reference are those of :class:`~robustctl.controllers.composed_smc.ComposedSMC`. Controller state:
    the integral ``v`` (n).

    Parameters
    ----------
    n : int
        Number of channels.
    A_q, A_v : Mat["n", "n"]
        Nominal drift matrices [1/s^2], [1/s] (default 0).
    B_nominal : tuple or None
        Nominal input matrix (n x n) [units of q / s^2 per unit of u]; None: the identity.
    lam : Vec["n"]
        Surface slope [1/s]; > 0.
    k1 : Vec["n"]
        Gain of ``phi1`` [1/s]; > 0.
    k2 : Vec["n"]
        Gain of ``phi2`` [1/s^2]; > 0.
    mu1 : Vec["n"]
        Weight of the square-root term [units of sigma^(1/2)]; > 0.
    mu2 : Vec["n"]
        Weight of the linear term [-]; >= 0 (0: the super-twisting algorithm).

    Returns
    -------
    GeneralizedSuperTwisting
        A law of ``nu = n`` commands reading ``ny = 2n`` measurements; ``step`` writes ``u`` and the
        next ``v``.

    Notes
    -----
    ::

        sigma  = ed + lam e,   eddot = -lam ed - k1 phi1(sigma) + v,   v' = -k2 phi2(sigma)
        phi1(s) = mu1 |s|^(1/2) sgn(s) + mu2 s
        phi2(s) = (mu1^2 / 2) sgn(s) + (3/2) mu1 mu2 |s|^(1/2) sgn(s) + mu2^2 s

    and ``u = B^-1 (qdd_d + eddot - A_q q - A_v q')``. With ``mu2 = 0`` this is
    ``ComposedSMC(reaching="super-twisting", k=k1 mu1, k2=k2 mu1^2 / 2)``, bit for bit when ``mu1 = 1``.
    Moreno's quadratic Lyapunov function ``V = zeta^T P zeta``, ``zeta = (phi1(sigma), v + d)``, and its
    convergence-time bound: :func:`robustctl.analysis.gsta_lyapunov.gsta_lyapunov`. Implemented from
    the equations above; the papers' text was not consulted.

    References
    ----------
    Moreno (2009), "A linear framework for the robust stability analysis of a generalized
    super-twisting algorithm", 6th CCE, Mexico; Moreno & Osorio (2012), IEEE TAC 57(4); Castillo,
    Fridman & Moreno (2018), "Super-twisting algorithm in presence of time and state dependent
    perturbations", Int. J. Control 91(11).

    Examples
    --------
    >>> from robustctl.controllers.generalized_super_twisting import GeneralizedSuperTwisting
    >>> law = GeneralizedSuperTwisting(lam=2.0, k1=3.0, k2=4.0, mu1=1.0, mu2=1.5)
    >>> law.state_names
    ('v0',)
    >>> GeneralizedSuperTwisting(mu2=-1.0)
    Traceback (most recent call last):
    ...
    robustctl.errors.ParameterError: ...mu2...
    """

    lam: Vec["n"] = 1.0
    k1: Vec["n"] = 3.0
    k2: Vec["n"] = 4.0
    mu1: Vec["n"] = 1.0
    mu2: Vec["n"] = 1.0
    step = staticmethod(step)

    def __post_init__(self):
        n = self.check_channels(("lam", "k1", "k2", "mu1"))
        positive_vector("mu2", self.mu2, n, strict=False)

    @property
    def state_names(self):
        return tuple(f"v{j}" for j in range(self.n))
