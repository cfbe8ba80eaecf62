"""Quadrotor altitude and attitude dynamics, Chapter 4, (4.1)-(4.4) and (4.10).

State x = [z1, phi, theta, psi, z1dot, phidot, thetadot, psidot] (m, rad, m/s, rad/s);
input u = [total thrust (N), roll, pitch, yaw commands (N)]; d (4) additive accelerations.

    qddot = f(q, qdot) + g_o(q) Dg u + d                            (4.1), (4.10)
    f     = [-g0, -thetadot psidot (Jz - Jy)/Jx, -phidot psidot (Jx - Jz)/Jy, -thetadot phidot (Jy - Jx)/Jz]
    g_o   = diag(cos(theta) cos(phi) / m, l/Jx, l/Jy, l/Jz)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from .._validate import as_vector, positive
from .base import Plant


@njit(cache=True)
def deriv(t, x, u, d, p, dx):
    g0, m, Jx, Jy, Jz, l = p[0], p[1], p[2], p[3], p[4], p[5]
    phi, theta = x[1], x[2]
    zd, phid, thetad, psid = x[4], x[5], x[6], x[7]
    dx[0] = zd
    dx[1] = phid
    dx[2] = thetad
    dx[3] = psid
    dx[4] = -g0 + math.cos(theta) * math.cos(phi) / m * (p[6] * u[0]) + d[0]          # (4.1)
    dx[5] = -thetad * psid * (Jz - Jy) / Jx + l / Jx * (p[7] * u[1]) + d[1]          # (4.2)
    dx[6] = -phid * psid * (Jx - Jz) / Jy + l / Jy * (p[8] * u[2]) + d[2]            # (4.3)
    dx[7] = -thetad * phid * (Jy - Jx) / Jz + l / Jz * (p[9] * u[3]) + d[3]          # (4.4)


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical parameters (Section 4.5): mass [kg], inertias [kg m^2], arm length [m], gravity."""

    m: float = 6.804
    Jx: float = 0.6768
    Jy: float = 0.6768
    Jz: float = 0.011
    l: float = 0.6768
    g0: float = 9.81

    def __post_init__(self):
        for f in ("m", "Jx", "Jy", "Jz", "l", "g0"):
            positive(f, getattr(self, f))


@dataclass(frozen=True)
class Quadrotor(Plant):
    """True quadrotor: physical parameters and the unknown input-gain multipliers ``b`` = diag(Dg)."""

    params: QuadrotorParams = QuadrotorParams()
    b: tuple = (1.0, 1.0, 1.0, 1.0)
    deriv = staticmethod(deriv)
    state_names: ClassVar[tuple] = ("z1", "phi", "theta", "psi", "z1dot", "phidot", "thetadot", "psidot")
    input_names: ClassVar[tuple] = ("u1", "u2", "u3", "u4")

    def __post_init__(self):
        as_vector("b", self.b, 4)

    @property
    def nd(self) -> int:
        return 4

    def pack(self) -> np.ndarray:
        q = self.params
        return np.concatenate([[q.g0, q.m, q.Jx, q.Jy, q.Jz, q.l], as_vector("b", self.b, 4)])
