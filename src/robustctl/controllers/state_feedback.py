"""Full-state feedback, Section 2.1.1, (2.4): u = -K (y - r) (r = 0 when no reference is given)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_matrix
from .base import Controller


@njit(cache=True)
def step(t, Ts, y, r, c, z, u, znew):
    m, n = int(c[0]), int(c[1])
    nr = r.shape[0]
    for i in range(m):
        acc = 0.0
        for j in range(n):
            e = y[j] - (r[j] if j < nr else 0.0)
            acc -= c[2 + i * n + j] * e
        u[i] = acc


@dataclass(frozen=True)
class StateFeedback(Controller):
    """u = -K x with gain ``K`` (m, n), e.g. from :func:`robustctl.analysis.lti.place_gain`."""

    K: tuple = ((1.0,),)
    step = staticmethod(step)

    def __post_init__(self):
        as_matrix("K", self.K)

    @property
    def nu(self) -> int:
        return as_matrix("K", self.K).shape[0]

    def pack(self) -> np.ndarray:
        K = as_matrix("K", self.K)
        return np.concatenate([K.shape, K.ravel()]).astype(float)
