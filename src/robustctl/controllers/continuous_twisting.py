"""Continuous twisting algorithm (Torres-Gonzalez, Fridman & Moreno 2015; IJRNC 2017), per channel.

For each channel the sliding output is the error itself (relative degree 2), x1 = e, x2 = ed, and
the law commands the error acceleration with a continuous signal and a discontinuous integral:

    x1' = x2,   x2' = u + d
    u   = -k1 |x1|^(1/3) sgn(x1) - k2 |x2|^(1/2) sgn(x2) + eta
    eta' = -k3 sgn(x1) - k4 sgn(x2)

through the nominal model of :mod:`.smc_channels`. With x3 = eta + d and a Lipschitz perturbation,
|d'| <= L, the origin of (x1, x2, x3) is reached in finite time (a third-order sliding mode: the
command is continuous, its derivative switches); sampled at Ts, |x1| = O(Ts^3), |x2| = O(Ts^2),
|x3| = O(Ts) (homogeneity of degree -1 with weights (3, 2, 1)). The gains the papers give as an
example, ``continuous_twisting_gains(L)``: k1 = 25 L^(2/3), k2 = 15 L^(1/2), k3 = 2.3 L, k4 = 1.1 L
(recalled: the papers' text was not consulted here; the tests check the properties from theory).
eta advances with the engine's period Ts (Euler at the ticks).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import fail, positive
from ..component import Vec
from .smc_channels import NominalChannels, invert_nominal, nominal_drift, ref_entry
from .smc_surfaces import sgn


def init(t, y, r, c, z):
    for j in range(c.n):
        z[j] = c.eta0[j]


def step(t, Ts, y, r, c, z, u, znew):
    n = c.n
    mu = np.empty(n)
    for j in range(n):
        x1 = y[j] - ref_entry(r, j)
        x2 = y[n + j] - ref_entry(r, n + j)
        eta = z[j]
        w = -c.k1[j] * abs(x1) ** (1.0 / 3.0) * sgn(x1) - c.k2[j] * math.sqrt(abs(x2)) * sgn(x2) + eta
        mu[j] = ref_entry(r, 2 * n + j) + w - nominal_drift(c, y, j, n)
        znew[j] = eta - Ts * (c.k3[j] * sgn(x1) + c.k4[j] * sgn(x2))
    invert_nominal(c, mu, u, n)


@dataclass(frozen=True)
class ContinuousTwisting(NominalChannels):
    """Continuous twisting algorithm per channel, through the nominal channel model.

    The plant class, the nominal model (``A_q``, ``A_v``, ``B_nominal``), ``y = [q, q']`` and the
    reference are those of :class:`~robustctl.controllers.composed_smc.ComposedSMC`; the sliding
    output is the error itself (``x1 = e``, ``x2 = ed``). Controller state: ``eta`` (n).

    Parameters
    ----------
    n : int
        Number of channels.
    A_q, A_v : Mat["n", "n"]
        Nominal drift matrices [1/s^2], [1/s] (default 0).
    B_nominal : tuple or None
        Nominal input matrix (n x n) [units of q / s^2 per unit of u]; None: the identity.
    k1 : Vec["n"]
        Gain of ``|x1|^(1/3) sgn(x1)`` [units of q^(2/3) / s^2]; > 0.
    k2 : Vec["n"]
        Gain of ``|x2|^(1/2) sgn(x2)`` [units of q^(1/2) / s^(3/2)]; > 0.
    k3 : Vec["n"]
        Gain of ``sgn(x1)`` in ``eta'`` [units of q / s^3]; > k4.
    k4 : Vec["n"]
        Gain of ``sgn(x2)`` in ``eta'`` [units of q / s^3]; > 0.
    eta0 : Vec["n"]
        Initial integral [units of q / s^2] (default 0).

    Returns
    -------
    ContinuousTwisting
        A law of ``nu = n`` commands reading ``ny = 2n`` measurements; ``step`` writes ``u`` and the
        next ``eta``.

    Notes
    -----
    ::

        u    = -k1 |x1|^(1/3) sgn(x1) - k2 |x2|^(1/2) sgn(x2) + eta      (the error acceleration)
        eta' = -k3 sgn(x1) - k4 sgn(x2)

    and the input ``B^-1 (qdd_d + u - A_q q - A_v q')``. For ``x2' = u + d`` with ``|d'| <= L`` the
    state (x1, x2, eta + d) reaches 0 in finite time for suitable gains, e.g.
    :func:`continuous_twisting_gains`; sampled, ``|x1| = O(Ts^3)``, ``|x2| = O(Ts^2)``. The twisting
    structure of ``eta'`` needs ``k3 > k4`` (checked) and ``k4 > L`` in practice. Implemented from the
    equations above; the papers' text was not consulted.

    References
    ----------
    Torres-Gonzalez, Fridman & Moreno (2015), "Continuous twisting algorithm", 54th IEEE CDC;
    Torres-Gonzalez, Sanchez, Fridman & Moreno (2017), "Design of continuous twisting algorithm",
    Automatica 80 (and the IJRNC 2017 version).

    Examples
    --------
    >>> from robustctl.controllers.continuous_twisting import ContinuousTwisting, continuous_twisting_gains
    >>> law = ContinuousTwisting(**continuous_twisting_gains(1.0))
    >>> float(law.k1), float(law.k4), law.state_names
    (25.0, 1.1, ('eta0',))
    >>> ContinuousTwisting(k3=1.0, k4=2.0)
    Traceback (most recent call last):
    ...
    robustctl.errors.ParameterError: ...k3...
    """

    k1: Vec["n"] = 25.0
    k2: Vec["n"] = 15.0
    k3: Vec["n"] = 2.3
    k4: Vec["n"] = 1.1
    eta0: Vec["n"] = 0.0
    init = staticmethod(init)
    step = staticmethod(step)

    def __post_init__(self):
        self.check_channels(("k1", "k2", "k3", "k4"))
        k3, k4 = np.asarray(self.k3, float), np.asarray(self.k4, float)
        if np.any(k3 <= k4):
            fail("k3", self.k3, f"must exceed k4 = {np.atleast_1d(k4).tolist()} (the twisting integral needs k3 > k4)",
                 "raise k3 above k4 (the papers' example: k3 = 2.3 L, k4 = 1.1 L)")

    @property
    def state_names(self):
        return tuple(f"eta{j}" for j in range(self.n))


def continuous_twisting_gains(L: float) -> dict:
    """The example gains of Torres-Gonzalez, Fridman & Moreno for ``|d'| <= L``.

    Parameters
    ----------
    L : float
        Bound on the perturbation's derivative [units of q / s^3]; > 0.

    Returns
    -------
    dict
        ``k1 = 25 L^(2/3)``, ``k2 = 15 L^(1/2)``, ``k3 = 2.3 L``, ``k4 = 1.1 L`` (keyword arguments of
        :class:`ContinuousTwisting`).
    """
    L = positive("L", L)
    return dict(k1=25.0 * L ** (2.0 / 3.0), k2=15.0 * L ** 0.5, k3=2.3 * L, k4=1.1 * L)
