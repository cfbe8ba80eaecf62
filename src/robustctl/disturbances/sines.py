"""Sum-of-sines disturbance: d_j(t) = sum_k a_jk sin(w_jk t + phi_jk) + c_j."""
from __future__ import annotations

from dataclasses import dataclass

import math
import numpy as np

from .._validate import as_matrix, as_vector, fail
from ..component import Mat, derived
from .base import Disturbance


def dist(t, x, p, out):
    n, K = p.amplitude.shape
    for j in range(n):
        s = p.c[j]
        for k in range(K):
            s += p.amplitude[j, k] * math.sin(p.omega[j, k] * t + p.phi[j, k])
        out[j] = s


@dataclass(frozen=True)
class SumOfSines(Disturbance):
    """Per-channel sums of sinusoids. ``amplitude``, ``omega`` [rad/s], ``phase`` [rad]: (n, K);
    ``offset`` (n). The compiled code reads the phases and offsets with their defaults filled in
    (``phi``, zeros without ``phase``; ``c``, zeros without ``offset``)."""

    amplitude: Mat[None, None] = ((0.0,),)
    omega: Mat[None, None] = ((1.0,),)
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

    @derived
    def phi(self) -> np.ndarray:
        """Phases (n, K) [rad] (zeros when ``phase`` is not given)."""
        a = as_matrix("amplitude", self.amplitude)
        return np.zeros_like(a) if self.phase is None else as_matrix("phase", self.phase)

    @derived
    def c(self) -> np.ndarray:
        """Offsets (n) (zeros when ``offset`` is not given)."""
        n = self.nd
        return np.zeros(n) if self.offset is None else as_vector("offset", self.offset, n)
