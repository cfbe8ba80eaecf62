"""Reaching laws of :class:`~robustctl.controllers.composed_smc.ComposedSMC`: the commanded sigma-dot.

=================  ===============================================  ==========================
reaching law       sigma-dot                                        reference
=================  ===============================================  ==========================
CONSTANT           -k sgn(sigma)                                    Gao and Hung (1993)
EXPONENTIAL        -k sgn(sigma) - kq sigma                         Gao and Hung (1993)
POWER              -k |sigma|^alpha sgn(sigma),  0 < alpha < 1      Gao and Hung (1993)
SATURATION         -k sat(sigma / phi)  (boundary layer phi)        Slotine and Sastry (1983)
SUPER_TWISTING     -k |sigma|^(1/2) sgn(sigma) + v,  v' = -k2 sgn   Levant (1993)
FIXED_TIME         -(k |sigma|^alpha + kq |sigma|^pf) sgn(sigma),   Polyakov (2012), Lemma 1:
                   0 < alpha < 1 < pf                               T <= 1/(k(1-alpha)) + 1/(kq(pf-1))
=================  ===============================================  ==========================

The super-twisting integral v is controller state, advanced by the engine's sample period.
"""
from __future__ import annotations

import math
from enum import IntEnum

from numba import njit

from .smc_surfaces import sgn


class Reaching(IntEnum):
    """The reaching law: ``"constant"``, ``"exponential"``, ``"power"``, ``"saturation"``, ``"super-twisting"``, ``"fixed-time"``."""

    CONSTANT = 0
    EXPONENTIAL = 1
    POWER = 2
    SATURATION = 3
    SUPER_TWISTING = 4
    FIXED_TIME = 5


@njit(inline="always")
def reach(kind, s, v, k, kq, alpha, phi, pf):
    """The commanded sigma-dot for surface value ``s`` (``v``: the super-twisting integral)."""
    if kind == Reaching.CONSTANT:
        return -k * sgn(s)
    if kind == Reaching.EXPONENTIAL:
        return -k * sgn(s) - kq * s
    if kind == Reaching.POWER:
        return -k * (abs(s) ** alpha) * sgn(s)
    if kind == Reaching.SATURATION:
        return -k * min(1.0, max(-1.0, s / phi))
    if kind == Reaching.SUPER_TWISTING:
        return -k * math.sqrt(abs(s)) * sgn(s) + v
    return -(k * (abs(s) ** alpha) + kq * (abs(s) ** pf)) * sgn(s)
