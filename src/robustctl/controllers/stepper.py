"""Run a law one sample at a time from your own loop (hardware, HIL rig, another simulator).

    st = RiseQuadrotor().stepper(Ts=1e-3)
    st.init(t0, y0, r0)                  # state from the first measurement
    while running:
        u = st.step(t, y, r)             # every Ts; y, r: float64 arrays

Parameters are packed once and every buffer is preallocated, so a step costs one call of the
compiled law (about a microsecond from Python). ``u`` is an internal buffer overwritten by the
next step: copy it if you keep it. Same numbers as the engine and as
:meth:`Controller.step_once` (tests replay recorded runs through both).
"""
from __future__ import annotations

import numpy as np

from .._validate import positive


class Stepper:
    def __init__(self, controller, Ts: float):
        self.controller = controller
        self.Ts = positive("Ts", Ts)
        self._c = controller.packed()
        self._init, self._step = type(controller).init, type(controller).step
        self.u = np.zeros(controller.nu)
        self._z, self._zn = np.zeros(controller.nz), np.zeros(controller.nz)
        self._r0 = np.zeros(0)

    def init(self, t: float, y, r=None) -> None:
        y = np.ascontiguousarray(y, dtype=float)
        r = self._r0 if r is None else np.ascontiguousarray(r, dtype=float)
        self._z[:] = 0.0
        self._init(float(t), y, r, self._c, self._z)

    def step(self, t: float, y: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        self._step(t, self.Ts, y, self._r0 if r is None else r, self._c, self._z, self.u, self._zn)
        self._z, self._zn = self._zn, self._z
        return self.u

    @property
    def state(self) -> np.ndarray:
        """A copy of the controller state (for logging or hand-over to :meth:`Controller.step_once`)."""
        return self._z.copy()
