"""RISE for the quadrotor (4.16) with anti-windup against the rotor thrust limits.

The integrated law of :mod:`.rise_quadrotor`, mu_j = g_o,j u_j = mu0_j - (k1 + 1)(e2 - e2(0)) - I_j,
with I_j' = (k1 + 1) a2 e2 + beta sgn(e2), winds up when the rotors saturate: I keeps integrating
an error the actuators cannot remove. The law knows its *nominal* actuator (per-rotor limits
``f_min``, ``f_max`` and the mixing ratio ``kappa`` of :class:`~robustctl.actuators.RotorMixer`), so
it computes what the rotors deliver, u_sat = mix(clip(mix^-1 u)), and mu_sat_j = g_o,j u_sat_j:

* ``antiwindup="none"``: the law of :mod:`.rise_quadrotor`, bit for bit;
* ``"back-calculation"`` (Astrom & Hagglund 2006, Section 6.5; Fertik & Ross 1967):
  I_j' = (k1 + 1) a2 e2 + beta sgn(e2) + kb_j (mu_j - mu_sat_j), which drives mu toward what
  the rotors can deliver with time constant 1 / kb_j;
* ``"conditional"`` (conditional integration / clamping, Astrom & Hagglund 2006): the increment
  of I_j is dropped while channel j is saturated and the increment would push mu_j further out.

Both leave the law unchanged while no rotor saturates.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .._validate import fail, positive, positive_vector
from ..actuators.rotor_mixer import act as rotor_mix
from ..component import Vec
from .rise import rise_channel
from .rise_quadrotor import RiseQuadrotor, g_nominal


#: relative excess mu - mu_sat above which a channel counts as saturated
SATURATED = 1e-9


class AntiWindup(IntEnum):
    """``"none"``, ``"back-calculation"``, ``"conditional"``."""

    NONE = 0
    BACK_CALCULATION = 1
    CONDITIONAL = 2


def step(t, Ts, y, r, c, z, u, znew):
    mu = np.empty(4)
    for j in range(4):
        mu[j] = rise_channel(Ts, y, r, c.k1, c.beta, c.a1, c.a2, z, znew, 4, j)
        u[j] = mu[j] / g_nominal(y, c.nominal, j)
    if c.antiwindup == AntiWindup.NONE:
        return
    v = np.empty(4)
    rotor_mix(u, c, v)                     # what the nominal rotors deliver
    for j in range(4):
        excess = mu[j] - g_nominal(y, c.nominal, j) * v[j]
        if abs(excess) > SATURATED * (1.0 + abs(mu[j])):        # below: the mixing round trip's rounding only
            if c.antiwindup == AntiWindup.BACK_CALCULATION:
                znew[j] = znew[j] + Ts * c.kb[j] * excess
            elif excess * (z[j] - znew[j]) > 0.0:
                znew[j] = z[j]             # the increment would push mu further past the limit


@dataclass(frozen=True)
class RiseQuadrotorAW(RiseQuadrotor):
    """:class:`RiseQuadrotor` with ``antiwindup`` against nominal rotor limits [``f_min``, ``f_max``] N
    (mixing ratio ``kappa``); ``kb`` [1/s] the back-calculation gain per channel."""

    antiwindup: AntiWindup = AntiWindup.NONE
    f_max: float = 38.0
    f_min: float = 0.0
    kappa: float = 1.0
    kb: Vec[4] = (10.0, 10.0, 10.0, 10.0)
    step = staticmethod(step)

    def __post_init__(self):
        super().__post_init__()
        positive("f_max", self.f_max)
        positive("kappa", self.kappa)
        if self.f_min >= self.f_max:
            fail("f_min", self.f_min, f"must be below f_max = {self.f_max}", "give f_min < f_max")
        positive_vector("kb", self.kb, 4)
