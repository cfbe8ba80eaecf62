"""LTI plant, Section 2.1.1, (2.3): xdot = A x + B u + d."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from .._validate import as_matrix, fail
from ..component import Mat
from .base import Plant


def deriv(t, x, u, d, p, dx):
    n, m = p.B.shape
    for i in range(n):
        acc = d[i]
        for j in range(n):
            acc += p.A[i, j] * x[j]
        for j in range(m):
            acc += p.B[i, j] * u[j]
        dx[i] = acc


@dataclass(frozen=True)
class LinearPlant(Plant):
    """xdot = A x + B u + d with A (n, n), B (n, m)."""

    A: Mat[None, None] = ((0.0,),)
    B: Mat["nx", None] = ((1.0,),)
    deriv = staticmethod(deriv)

    def __post_init__(self):
        A = as_matrix("A", self.A)
        if A.shape[0] != A.shape[1]:
            fail("A", self.A, f"has shape {A.shape}", "give a square state matrix")
        as_matrix("B", self.B, (A.shape[0], None))

    @property
    def matrices(self):
        return as_matrix("A", self.A), as_matrix("B", self.B)

    @property
    def state_names(self):
        return tuple(f"x{i + 1}" for i in range(self.matrices[0].shape[0]))

    @property
    def input_names(self):
        return tuple(f"u{i + 1}" for i in range(self.matrices[1].shape[1]))
