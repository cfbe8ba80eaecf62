"""The zero reference (regulation to the origin)."""
from __future__ import annotations

from dataclasses import dataclass

from .._validate import positive_int
from .base import Reference


def ref(t, p, out):
    for j in range(out.shape[0]):
        out[j] = 0.0


@dataclass(frozen=True)
class Zero(Reference):
    """r(t) = 0 with ``n`` entries."""

    n: int = 0
    ref = staticmethod(ref)

    def __post_init__(self):
        positive_int("n", self.n, minimum=0)

    @property
    def nr(self) -> int:
        return self.n
