"""Plant contract.

A plant is the *true* system: ``xdot = f(t, x, u, d; p)``. Implement, in the plant's own file:

1. a frozen dataclass subclass of :class:`Plant` whose fields are the true physical
   parameters, validated in ``__post_init__``;
2. ``pack()`` returning those parameters as a float64 vector;
3. a module-level ``@njit`` function ``deriv(t, x, u, d, p, dx)`` that writes the state
   derivative into ``dx`` (``x``: state, ``u``: plant input held by the engine,
   ``d``: disturbance vector of length ``nd``, ``p``: the packed parameters), and set
   ``deriv = staticmethod(deriv)`` on the class;
4. the dimensions ``nx``, ``nu``, ``nd`` and the names of states and inputs.

The engine alone integrates ``deriv``; a plant never advances time itself.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..component import Component


@dataclass(frozen=True)
class Plant(Component):
    numba_functions: ClassVar[tuple[str, ...]] = ("deriv",)
    state_names: ClassVar[tuple[str, ...]] = ()
    input_names: ClassVar[tuple[str, ...]] = ()

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.input_names)

    @property
    def nd(self) -> int:
        """Length of the disturbance vector ``d`` the plant accepts (default: one per state)."""
        return self.nx

    def rhs(self, t: float, x, u, d=None) -> np.ndarray:
        """Evaluate ``f(t, x, u, d)`` from Python (convenience; the engine calls ``deriv`` directly)."""
        x = np.ascontiguousarray(x, dtype=float)
        u = np.ascontiguousarray(np.atleast_1d(u), dtype=float)
        d = np.zeros(self.nd) if d is None else np.ascontiguousarray(np.atleast_1d(d), dtype=float)
        dx = np.empty_like(x)
        type(self).deriv(float(t), x, u, d, self.pack(), dx)
        return dx
