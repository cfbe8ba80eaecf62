"""Scalar plant whose control direction is unknown and changes, Chapter 6, (6.15):

    xdot = f1 x + a sin(w t) + b(t, x) u + d,   b(t, x) = b0 s_t(t) s_x(x)

s_t(t) = (-1)^(number of flip times <= t) (up to four flips; NaN entries unused) and
s_x(x) = -1 where x > x_flip (the direction also depends on the state; x_flip = inf: never).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from .._validate import as_vector, fail, finite
from .base import Plant

MAX_FLIPS = 4


@njit(inline="always", cache=True)
def direction(t, x0, p):
    s = 1.0
    for i in range(MAX_FLIPS):
        if t >= p[5 + i]:               # NaN compares False: unused slot
            s = -s
    if x0 > p[4]:
        s = -s
    return s


@njit(cache=True)
def deriv(t, x, u, d, p, dx):
    dx[0] = p[0] * x[0] + p[1] * math.sin(p[2] * t) + p[3] * direction(t, x[0], p) * u[0] + d[0]


@dataclass(frozen=True)
class SwitchingDirection(Plant):
    f1: float = 0.5
    a: float = 0.5
    w: float = 2.0
    b0: float = 1.0
    x_flip: float = math.inf
    flip_times: tuple = ()
    deriv = staticmethod(deriv)
    state_names: ClassVar[tuple] = ("x",)
    input_names: ClassVar[tuple] = ("u",)

    def __post_init__(self):
        for f in ("f1", "a", "w", "b0"):
            finite(f, getattr(self, f))
        if self.b0 == 0:
            fail("b0", self.b0, "is zero: the input has no effect", "give a nonzero gain magnitude")
        ft = as_vector("flip_times", self.flip_times) if len(self.flip_times) else np.zeros(0)
        if ft.size > MAX_FLIPS:
            fail("flip_times", self.flip_times, f"has more than {MAX_FLIPS} entries", f"give at most {MAX_FLIPS}")

    def pack(self) -> np.ndarray:
        ft = np.full(MAX_FLIPS, np.nan)
        ft[:len(self.flip_times)] = self.flip_times
        return np.concatenate([[self.f1, self.a, self.w, self.b0, self.x_flip], ft])

    def gain(self, t, x) -> np.ndarray:
        """b(t, x) on arrays (for condition checks)."""
        p = self.pack()
        t, x = np.broadcast_arrays(np.asarray(t, float), np.asarray(x, float))
        return np.array([self.b0 * direction(ti, xi, p) for ti, xi in zip(t.ravel(), x.ravel())]).reshape(t.shape)

    def drift(self, t, x) -> np.ndarray:
        return self.f1 * np.asarray(x, float) + self.a * np.sin(self.w * np.asarray(t, float))
