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
from ..component import Params, Vec
from .base import Plant


@njit(inline="always")
def drift(x, g0, Jx, Jy, Jz, j):
    """Entry j of f(x, xdot) of (4.1)-(4.4); also the controllers' nominal model (nominal g0, J)."""
    if j == 0:
        return -g0
    if j == 1:
        return -x[6] * x[7] * (Jz - Jy) / Jx
    if j == 2:
        return -x[5] * x[7] * (Jx - Jz) / Jy
    return -x[6] * x[5] * (Jy - Jx) / Jz


@njit(inline="always")
def gain(x, m, Jx, Jy, Jz, l, j):
    """Diagonal entry j of g_o(x) = diag(cos(theta) cos(phi)/m, l/Jx, l/Jy, l/Jz)."""
    if j == 0:
        return math.cos(x[2]) * math.cos(x[1]) / m
    return l / (Jx if j == 1 else (Jy if j == 2 else Jz))


@njit(inline="always")
def dynamics(x, u, d, q, b, dx):
    """(4.1)-(4.4), (4.10) with physical parameters ``q`` (a QuadrotorParams record) and input multipliers b."""
    g0, m, Jx, Jy, Jz, l = q.g0, q.m, q.Jx, q.Jy, q.Jz, q.l
    for j in range(4):
        dx[j] = x[4 + j]
        dx[4 + j] = drift(x, g0, Jx, Jy, Jz, j) + gain(x, m, Jx, Jy, Jz, l, j) * (b[j] * u[j]) + d[j]


def _on_rows(fn, q, qd, *params) -> np.ndarray:
    """Channel function ``fn(x, *params, j)`` (the ones the kernels use) on rows of (q, qd), (..., 4)."""
    x = np.concatenate(np.broadcast_arrays(np.asarray(q, float), np.asarray(qd, float)), -1)
    f = np.array([[fn(xi, *params, j) for j in range(4)] for xi in x.reshape(-1, 8)])
    return f.reshape(x.shape[:-1] + (4,))


def deriv(t, x, u, d, p, dx):
    dynamics(x, u, d, p.params, p.b, dx)


@dataclass(frozen=True)
class QuadrotorParams(Params):
    """Physical parameters (Section 4.5): mass [kg], inertias [kg m^2], arm length [m], gravity [m/s^2].

    One declaration for the true plant and for every law's nominal model (``p.params.m`` in the
    plant, ``c.nominal.m`` in a law)."""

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
    b: Vec[4] = (1.0, 1.0, 1.0, 1.0)
    deriv = staticmethod(deriv)
    state_names: ClassVar[tuple] = ("z1", "phi", "theta", "psi", "z1dot", "phidot", "thetadot", "psidot")
    input_names: ClassVar[tuple] = ("u1", "u2", "u3", "u4")
    units: ClassVar[dict] = {"z1": "m", "phi": "rad", "theta": "rad", "psi": "rad", "z1dot": "m/s", "phidot": "rad/s",
                                     "thetadot": "rad/s", "psidot": "rad/s", "u1": "N", "u2": "N", "u3": "N", "u4": "N"}

    def __post_init__(self):
        as_vector("b", self.b, 4)

    @property
    def nd(self) -> int:
        return 4

    def drift(self, q, qd) -> np.ndarray:
        """f(x, xdot) of (4.1)-(4.4) on rows of configurations ``q`` and rates ``qd`` (..., 4)."""
        p = self.params
        return _on_rows(drift, q, qd, p.g0, p.Jx, p.Jy, p.Jz)

    def input_gain(self, q, t=None) -> np.ndarray:
        """True diagonal input gain g_o(x) Dg on rows of configurations ``q`` (..., 4) (at times ``t``)."""
        p = self.params
        go = _on_rows(gain, q, np.zeros_like(np.asarray(q, float)), p.m, p.Jx, p.Jy, p.Jz, p.l)
        return go * (self.b_at(t) if t is not None else np.asarray(self.b, float))

    def b_at(self, t) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.b, float), np.shape(t) + (4,))


def deriv_flip(t, x, u, d, p, dx):
    if t < p.t_flip:                   # b before / after the flip time
        dynamics(x, u, d, p.params, p.b, dx)
    else:
        dynamics(x, u, d, p.params, p.b_after, dx)


@dataclass(frozen=True)
class QuadrotorSignFlip(Quadrotor):
    """The quadrotor whose input multipliers change from ``b`` to ``b_after`` at ``t_flip`` (any signs:
    Chapter 6's unknown, changing control direction)."""

    b_after: Vec[4] = (1.0, 1.0, 1.0, 1.0)
    t_flip: float = math.inf
    deriv = staticmethod(deriv_flip)

    def __post_init__(self):
        as_vector("b", self.b, 4)
        as_vector("b_after", self.b_after, 4)

    def b_at(self, t) -> np.ndarray:
        """Multipliers in force at times t, (..., 4)."""
        t = np.asarray(t, float)[..., None]
        return np.where(t < self.t_flip, np.asarray(self.b, float), np.asarray(self.b_after, float))
