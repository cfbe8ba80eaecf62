"""Per-channel ramp plus sinusoid: q_d,j(t) = c_j + v_j t + a_j sin(w_j t + phi_j).

Output layout [q_d (n), qd_d (n)]. Covers the Chapter 4 trajectory (4.39)
(c = [6, 0, 0, 0], v = [0.1, 0, 0, 0], a = [0, a, a, a], w = 0.1, phi = [0, 0, pi/3, pi/6])
and the Chapter 6 one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_vector, fail
from .base import Reference


@njit(cache=True)
def ref(t, p, out):
    n = int(p[0])
    for j in range(n):
        c, v, a, w, ph = p[1 + j], p[1 + n + j], p[1 + 2 * n + j], p[1 + 3 * n + j], p[1 + 4 * n + j]
        out[j] = c + v * t + a * math.sin(w * t + ph)
        out[n + j] = v + a * w * math.cos(w * t + ph)


@dataclass(frozen=True)
class RampSine(Reference):
    offset: tuple = (0.0,)
    slope: tuple = (0.0,)
    amplitude: tuple = (0.0,)
    omega: tuple = (0.0,)
    phase: tuple = (0.0,)
    ref = staticmethod(ref)

    def __post_init__(self):
        n = len(as_vector("offset", self.offset))
        for f in ("slope", "amplitude", "omega", "phase"):
            v = np.atleast_1d(np.asarray(getattr(self, f), dtype=float))
            if v.size not in (1, n):
                fail(f, getattr(self, f), f"has {v.size} entries, offset has {n}", f"give 1 or {n} entries")
            as_vector(f, v)

    @property
    def n(self) -> int:
        return len(self.offset)

    @property
    def nr(self) -> int:
        return 2 * self.n

    def pack(self) -> np.ndarray:
        n = self.n
        vecs = [np.broadcast_to(np.atleast_1d(np.asarray(getattr(self, f), dtype=float)), (n,))
                for f in ("offset", "slope", "amplitude", "omega", "phase")]
        return np.concatenate([[n], *vecs])

    def bounds(self, derivative: int) -> np.ndarray:
        """Bound on abs(d^k q_d / dt^k) per channel (k >= 2: a w^k)."""
        a, w = np.abs(self.pack()[1 + 2 * self.n:1 + 4 * self.n].reshape(2, self.n))
        if derivative < 2:
            raise ValueError("bounds are given for derivatives >= 2")
        return a * w ** derivative


def quadrotor_trajectory(a: float = 20 * math.pi / 180) -> RampSine:
    """x_d(t) of Section 4.5, (4.39)."""
    return RampSine(offset=(6.0, 0, 0, 0), slope=(0.1, 0, 0, 0), amplitude=(0.0, a, a, a),
                    omega=(0.0, 0.1, 0.1, 0.1), phase=(0.0, 0.0, math.pi / 3, math.pi / 6))
