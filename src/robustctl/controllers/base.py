"""Controller contract.

A controller is built from a *nominal* model and gains; it never receives the true plant,
the disturbance, or the plant's internals. Implement, in the law's own file:

1. a frozen dataclass subclass of :class:`Controller` (nominal parameters and gains,
   validated in ``__post_init__``) with ``pack()``;
2. ``init(t, y, r, c, z)``: write the initial controller state ``z`` from the first
   measurement ``y`` and reference ``r`` (``c``: packed gains);
3. ``step(t, Ts, y, r, c, z, u, znew)``: write the control ``u`` held over the coming
   period and the next state ``znew``. ``Ts`` is the engine's sample period: a controller
   never keeps a ``dt`` of its own, so integrals advance with the period actually used;
4. the dimensions ``nu`` (controls) and ``nz`` (controller states), and ``state_names``.

``y`` is the measured plant state (same layout as the plant's ``x``), ``r`` the reference
vector (layout fixed by the reference; for second-order plants [q_d, qd_d]).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from ..component import Component


@njit(cache=True)
def no_state_init(t, y, r, c, z):
    """``init`` for laws with no internal state."""
    pass


@dataclass(frozen=True)
class Controller(Component):
    numba_functions: ClassVar[tuple[str, ...]] = ("init", "step")
    init = staticmethod(no_state_init)
    state_names: ClassVar[tuple[str, ...]] = ()

    @property
    def nu(self) -> int:
        raise NotImplementedError

    @property
    def nz(self) -> int:
        return len(self.state_names)

    # ---- the step API: run the law one sample at a time outside the engine ----
    def packed(self) -> np.ndarray:
        """``pack()`` computed once per (immutable) instance."""
        p = self.__dict__.get("_packed_cache")
        if p is None:
            p = np.ascontiguousarray(self.pack(), dtype=float)
            object.__setattr__(self, "_packed_cache", p)
        return p

    def _sizes(self) -> tuple[int, int]:
        sz = self.__dict__.get("_sizes_cache")
        if sz is None:
            sz = (self.nu, self.nz)
            object.__setattr__(self, "_sizes_cache", sz)
        return sz

    def initial_state(self, t: float, y, r=None) -> np.ndarray:
        """Controller state from the first measurement ``y`` (and reference ``r``)."""
        y = np.ascontiguousarray(y, dtype=float)
        r = np.zeros(0) if r is None else np.ascontiguousarray(r, dtype=float)
        z = np.zeros(self._sizes()[1])
        type(self).init(float(t), y, r, self.packed(), z)
        return z

    def stepper(self, Ts: float):
        """An allocation-free loop object for this law at period ``Ts`` (see :class:`.stepper.Stepper`)."""
        from .stepper import Stepper
        return Stepper(self, Ts)

    def step_once(self, state, t: float, y, r, Ts: float):
        """One controller tick: returns ``(u, next_state)``; ``state`` is not modified."""
        y = np.ascontiguousarray(y, dtype=float)
        r = np.zeros(0) if r is None else np.ascontiguousarray(r, dtype=float)
        nu, nz = self._sizes()
        u = np.zeros(nu)
        znew = np.zeros(nz)
        type(self).step(float(t), float(Ts), y, r, self.packed(), np.ascontiguousarray(state, dtype=float), u, znew)
        return u, znew
