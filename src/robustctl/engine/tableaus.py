"""Explicit Runge-Kutta methods as data: a Butcher tableau and an order (diffrax style)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import choice


@dataclass(frozen=True)
class ButcherTableau:
    """Explicit Runge-Kutta tableau: stage matrix ``a`` (strictly lower), weights ``b``, nodes ``c``."""

    name: str
    a: tuple
    b: tuple
    c: tuple
    order: int

    def arrays(self):
        return (np.array(self.a, dtype=float), np.array(self.b, dtype=float), np.array(self.c, dtype=float))

    @property
    def stages(self) -> int:
        return len(self.b)


EULER = ButcherTableau("euler", ((0.0,),), (1.0,), (0.0,), 1)
HEUN = ButcherTableau("heun", ((0.0, 0.0), (1.0, 0.0)), (0.5, 0.5), (0.0, 1.0), 2)
RK3 = ButcherTableau("rk3", ((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (-1.0, 2.0, 0.0)),
                     (1 / 6, 2 / 3, 1 / 6), (0.0, 0.5, 1.0), 3)
RK4 = ButcherTableau("rk4", ((0.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, 0.0), (0.0, 0.5, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)),
                     (1 / 6, 1 / 3, 1 / 3, 1 / 6), (0.0, 0.5, 0.5, 1.0), 4)

METHODS = {t.name: t for t in (EULER, HEUN, RK3, RK4)}


def get_method(name: str) -> ButcherTableau:
    return METHODS[choice("integration method", name, METHODS)]
