"""Sum-of-sines disturbance: d_j(t) = sum_k a_jk sin(w_jk t + phi_jk) + c_j."""
from __future__ import annotations

from dataclasses import dataclass

import math
import numpy as np
from numba import njit

from .._validate import as_matrix, as_vector, fail
from .base import Disturbance


@njit(cache=True)
def dist(t, x, p, out):
    # p = [n, K, a (n*K), w (n*K), phi (n*K), c (n)]
    n = int(p[0])
    K = int(p[1])
    o = 2
    for j in range(n):
        s = p[o + 3 * n * K + j]
        for k in range(K):
            idx = j * K + k
            s += p[o + idx] * math.sin(p[o + n * K + idx] * t + p[o + 2 * n * K + idx])
        out[j] = s


@dataclass(frozen=True)
class SumOfSines(Disturbance):
    """Per-channel sums of sinusoids. ``amplitude``, ``omega`` [rad/s], ``phase`` [rad]: (n, K)."""

    amplitude: tuple = ((0.0,),)
    omega: tuple = ((1.0,),)
    phase: tuple | None = None
    offset: tuple | None = None
    dist = staticmethod(dist)

    def __post_init__(self):
        a = as_matrix("amplitude", self.amplitude)
        w = as_matrix("omega", self.omega)
        if w.shape != a.shape:
            fail("omega", self.omega, f"has shape {w.shape} but amplitude has {a.shape}", "give one frequency per amplitude")
        if self.phase is not None and as_matrix("phase", self.phase).shape != a.shape:
            fail("phase", self.phase, "does not match the shape of amplitude", "give one phase per amplitude")
        if self.offset is not None:
            as_vector("offset", self.offset, a.shape[0])

    @property
    def nd(self) -> int:
        return as_matrix("amplitude", self.amplitude).shape[0]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Upper bounds on abs(d_j) and abs(d_j') (sum of abs amplitudes, times frequencies)."""
        a = np.abs(as_matrix("amplitude", self.amplitude))
        w = np.abs(as_matrix("omega", self.omega))
        c = np.zeros(a.shape[0]) if self.offset is None else np.abs(as_vector("offset", self.offset))
        return a.sum(1) + c, (a * w).sum(1)

    def pack(self) -> np.ndarray:
        a = as_matrix("amplitude", self.amplitude)
        n, K = a.shape
        w = as_matrix("omega", self.omega)
        ph = np.zeros_like(a) if self.phase is None else as_matrix("phase", self.phase)
        c = np.zeros(n) if self.offset is None else as_vector("offset", self.offset, n)
        return np.concatenate([[n, K], a.ravel(), w.ravel(), ph.ravel(), c])
