"""Per-channel linear sliding surface shared by the Chapter 6 laws (SR-SMC and its baselines).

For n channels, ``order`` 1 (y = [q], r = [q_d]) or 2 (y = [q, qdot], r = [q_d, qd_d]):

    sigma_j = c_j e_j  (+ d_j edot_j for order 2),   e = y - r (no reference: regulation to 0)

:class:`SurfaceLaw` holds n, order, c, d with their checks; a law's packed parameters start
[n, order, *head, c (n), d (n), ...] so its step reads c at 2 + len(head).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import as_vector, choice, positive_vector
from .base import Controller


@njit(inline="always", cache=True)
def surface(y, r, cc, dd, j, n, order):
    sig = cc * (y[j] - (r[j] if r.shape[0] > j else 0.0))
    if order == 2:
        sig += dd * (y[n + j] - (r[n + j] if r.shape[0] > n + j else 0.0))
    return sig


@dataclass(frozen=True)
class SurfaceLaw(Controller):
    n: int = 1
    order: int = 1
    c: tuple = (1.0,)
    d: tuple = (0.0,)

    def check(self, *positive: str, free: tuple = ()):
        """Validate the surface and the law's per-channel fields (``positive`` > 0, ``free`` finite)."""
        if self.order not in (1, 2):
            choice("order", str(self.order), ("1", "2"))
        positive_vector("c", self.c, self.n)
        positive_vector("d", self.d, self.n, strict=False)
        for f in positive:
            positive_vector(f, getattr(self, f), self.n)
        for f in free:
            as_vector(f, getattr(self, f), self.n)

    @property
    def nu(self) -> int:
        return self.n

    def pack_fields(self, *fields: str, head=()) -> np.ndarray:
        return np.concatenate([[self.n, self.order, *head], *(as_vector(f, getattr(self, f), self.n)
                                                              for f in ("c", "d", *fields))])

    def sigma(self, e, edot=None) -> np.ndarray:
        """sigma on arrays of errors (..., n)."""
        s = np.asarray(self.c) * np.asarray(e, float)
        return s if self.order == 1 or edot is None else s + np.asarray(self.d) * np.asarray(edot, float)
