"""Per-rotor thrust limits for the Chapter 4 quadrotor, mixed to total thrust and the three commands.

Plus configuration (rotor 1 front, 2 right, 3 back, 4 left; 1 and 3 spin one way, 2 and 4 the
other). With rotor thrusts f_i the plant's inputs are

    u1 = f1 + f2 + f3 + f4,   u2 = f4 - f2,   u3 = f3 - f1,   u4 = kappa (f1 - f2 + f3 - f4)

(u2, u3, u4 enter (4.2)-(4.4) through l/J, so they are forces at the arm; ``kappa`` is the
rotor drag-to-thrust ratio divided by l, a parameter of ours: the dissertation gives only the
38 N per-rotor limit). The actuator inverts the mixing for the commanded u, clips each rotor to
[f_min, f_max] and mixes back: the plant receives what the rotors can deliver.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import fail, finite, positive
from .base import Actuator


def act(u, p, v):
    fmin, fmax, kappa = p.f_min, p.f_max, p.kappa
    q, y = 0.25 * u[0], 0.25 * u[3] / kappa       # rotor thrusts f = M^-1 u, each clipped (no allocation:
    f0 = min(fmax, max(fmin, q - 0.5 * u[2] + y))  # this runs every period)
    f1 = min(fmax, max(fmin, q - 0.5 * u[1] - y))
    f2 = min(fmax, max(fmin, q + 0.5 * u[2] + y))
    f3 = min(fmax, max(fmin, q + 0.5 * u[1] - y))
    v[0] = f0 + f1 + f2 + f3
    v[1] = f3 - f1
    v[2] = f2 - f0
    v[3] = kappa * (f0 - f1 + f2 - f3)


@dataclass(frozen=True)
class RotorMixer(Actuator):
    """Each rotor's thrust limited to [f_min, f_max] N (38 N per rotor in Section 4.5)."""

    f_max: float = 38.0
    f_min: float = 0.0
    kappa: float = 1.0
    act = staticmethod(act)

    def __post_init__(self):
        positive("f_max", self.f_max)
        finite("f_min", self.f_min)
        positive("kappa", self.kappa)
        if self.f_min >= self.f_max:
            fail("f_min", self.f_min, f"must be below f_max = {self.f_max}", "give f_min < f_max (0 for rotors "
                 "that cannot reverse)")

    @property
    def n(self) -> int:
        return 4

    def thrusts(self, u) -> np.ndarray:
        """Rotor thrusts asked for by commands ``u`` (..., 4), before the limits."""
        return np.asarray(u, dtype=float) @ np.linalg.inv(self.mixing()).T

    def mixing(self) -> np.ndarray:
        """Matrix M with u = M f."""
        k = self.kappa
        return np.array([[1.0, 1.0, 1.0, 1.0], [0.0, -1.0, 0.0, 1.0], [-1.0, 0.0, 1.0, 0.0], [k, -k, k, -k]])

    def saturated(self, u) -> np.ndarray:
        """True where some rotor would leave [f_min, f_max] for commands ``u`` (..., 4)."""
        f = self.thrusts(u)
        return np.any((f > self.f_max) | (f < self.f_min), axis=-1)
