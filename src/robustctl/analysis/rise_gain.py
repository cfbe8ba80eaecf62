"""RISE sufficient gain conditions: (2.101), (4.19) and (5.34).

    beta > (zeta_Nd + zeta_Nddot / a2) / (1 - eps)       (eps = 0 gives (2.101))

``zeta_Nd``, ``zeta_Nddot`` bound abs(N_d) and abs(dN_d/dt). When they are not known in closed
form they are estimated from a simulated (or recorded) N_d(t) by :func:`estimate_bounds`:
the maximum over the record of abs(N_d) and of its central-difference derivative, times a
safety factor (default 1.0: the estimate is a lower bound on the true supremum, so a
"satisfied" verdict from estimated bounds is evidence, not proof).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import as_vector, in_range, positive


@dataclass(frozen=True)
class GainCheck:
    beta: np.ndarray
    required: np.ndarray
    satisfied: np.ndarray
    margin: np.ndarray          # beta - required (positive = satisfied)
    zeta_Nd: np.ndarray
    zeta_Nddot: np.ndarray

    def summary(self) -> str:
        return "; ".join(f"ch{j}: beta {b:.3g} vs required {r:.3g} ({'ok' if s else 'VIOLATED'}, margin {m:+.3g})"
                         for j, (b, r, s, m) in enumerate(zip(self.beta, self.required, self.satisfied, self.margin)))


def estimate_bounds(t, Nd, *, safety: float = 1.0):
    """Bounds on abs(N_d) and abs(N_d') from samples; Nd has time on axis 0, channels on axis 1."""
    positive("safety", safety)
    t = np.asarray(t, float)
    Nd = np.asarray(Nd, float).reshape(t.size, -1)
    dNd = np.gradient(Nd, t, axis=0)
    return safety * np.max(np.abs(Nd), 0), safety * np.max(np.abs(dNd), 0)


def check_gain(beta, a2, zeta_Nd, zeta_Nddot, *, eps: float = 0.0, scale: float | None = None) -> GainCheck:
    """Evaluate beta > (zeta_Nd + zeta_Nddot / a2) / (1 - eps); with ``scale`` the divisor is ``scale``
    instead (the form (5.34) divides by eps of Assumption 3)."""
    beta = as_vector("beta", np.atleast_1d(beta))
    n = beta.size
    a2 = np.broadcast_to(as_vector("a2", np.atleast_1d(a2)), (n,))
    zN = np.broadcast_to(np.atleast_1d(np.asarray(zeta_Nd, float)), (n,))
    zD = np.broadcast_to(np.atleast_1d(np.asarray(zeta_Nddot, float)), (n,))
    div = (1.0 - in_range("eps", eps, 0.0, 1.0, closed=True)) if scale is None else positive("scale", scale)
    req = (zN + zD / a2) / div
    return GainCheck(beta, req, beta > req, beta - req, zN, zD)
