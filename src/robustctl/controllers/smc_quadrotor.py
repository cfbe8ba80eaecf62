"""Baseline for Chapter 4: classic first-order sliding mode per channel through the nominal model.

    s_j = edot_j + a1_j e_j                                     e = q - q_d
    u_j = ( -f_o,j(x) - a1_j edot_j - K_j sw(s_j) ) / g_o,j(x)

with the nominal drift f_o and gain g_o of (4.1)-(4.4) (nominal m, J, l, g0) and
sw = sgn (``switching = "sign"``, discontinuous) or sat(s / phi) (``"sat"``, boundary layer of
width ``phi``). With the true gain g = g_o Dg the reaching condition needs
b_j K_j > |(1 - b_j)(f_o,j + a1 edot_j) + d_j - qddot_d,j| along the motion; the sampled sgn
term chatters with amplitude about K_j / g_o,j at the control rate.
"""
from __future__ import annotations

from dataclasses import dataclass

from .._validate import positive_vector
from ..component import Vec
from ..plants.quadrotor import QuadrotorParams, drift, gain
from .base import Controller
from .smc import Switching, switch


def step(t, Ts, y, r, c, z, u, znew):
    m, Jx, Jy, Jz, l, g0 = c.nominal.m, c.nominal.Jx, c.nominal.Jy, c.nominal.Jz, c.nominal.l, c.nominal.g0
    for j in range(4):
        e = y[j] - r[j]
        ed = y[4 + j] - r[4 + j]
        s = ed + c.a1[j] * e
        v = -drift(y, g0, Jx, Jy, Jz, j) - c.a1[j] * ed - c.K[j] * switch(s, c.phi[j], c.switching)
        u[j] = v / gain(y, m, Jx, Jy, Jz, l, j)


@dataclass(frozen=True)
class SmcQuadrotor(Controller):
    """Sign (or boundary-layer) sliding mode on the nominal quadrotor ``nominal``."""

    nominal: QuadrotorParams = QuadrotorParams()
    a1: Vec[4] = (1.0, 1.0, 1.0, 1.0)
    K: Vec[4] = (8.0, 2.0, 2.0, 2.0)
    switching: Switching = Switching.SIGN
    phi: Vec[4] = (0.05, 0.05, 0.05, 0.05)
    step = staticmethod(step)

    def __post_init__(self):
        for f in ("a1", "K", "phi"):
            positive_vector(f, getattr(self, f), 4)

    @property
    def nu(self) -> int:
        return 4

    @property
    def ny(self) -> int:
        return 8

    @property
    def nr(self) -> int:
        return 8
