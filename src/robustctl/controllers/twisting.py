"""Twisting second-order sliding mode (Levant 1993; Emel'yanov, Korovin & Levantovsky 1986).

For each channel the sliding output is the error itself, s = e (relative degree 2), and the law
commands the error acceleration

    eddot = -r1 sgn(e) - r2 sgn(ed),      r1 > r2 > 0

through the nominal model of :mod:`.smc_channels`. With a matched perturbation |d| <= C
(after the nominal inversion, unit input gain) the conditions of Levant (1993),
r1 - r2 > C and r2 > C, give convergence of (e, ed) to 0 in finite time; with sample period Ts
the accuracy is |e| = O(Ts^2), |ed| = O(Ts) (Levant 1993, Theorem 3). See
:func:`twisting_conditions`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import fail, positive_vector
from ..component import Vec
from .smc_channels import NominalChannels, invert_nominal, nominal_drift, ref_entry
from .smc_surfaces import sgn


def step(t, Ts, y, r, c, z, u, znew):
    n = c.n
    mu = np.empty(n)
    for j in range(n):
        e = y[j] - ref_entry(r, j)
        ed = y[n + j] - ref_entry(r, n + j)
        w = -c.r1[j] * sgn(e) - c.r2[j] * sgn(ed)
        mu[j] = ref_entry(r, 2 * n + j) + w - nominal_drift(c, y, j, n)
    invert_nominal(c, mu, u, n)


@dataclass(frozen=True)
class Twisting(NominalChannels):
    """Twisting law per channel: ``r1`` > ``r2`` > 0 [units of q / s^2] (see the module docstring)."""

    r1: Vec["n"] = 2.0
    r2: Vec["n"] = 1.0
    step = staticmethod(step)

    def __post_init__(self):
        n = self.check_channels()
        r1 = positive_vector("r1", self.r1, n)
        r2 = positive_vector("r2", self.r2, n)
        if np.any(r1 <= r2):
            fail("r1", self.r1, f"must exceed r2 = {r2.tolist()} (twisting needs r1 > r2 > 0)", "raise r1 above r2")


def twisting_conditions(r1, r2, C) -> np.ndarray:
    """Levant's (1993) sufficient conditions per channel for |d| <= C: r1 - r2 > C and r2 > C."""
    r1, r2, C = (np.asarray(v, float) for v in (r1, r2, C))
    return (r1 - r2 > C) & (r2 > C)
