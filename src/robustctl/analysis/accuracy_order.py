"""Sliding accuracy versus sample period: the order p in sup |sigma| ~ Ts^p, fitted over a range of Ts.

Levant (1993; 2003): with sample period Ts a first-order sliding mode keeps |sigma| = O(Ts), a
second-order one (super-twisting on sigma, twisting on a relative-degree-2 output) |sigma| = O(Ts^2).
:func:`accuracy_order` runs one closed loop per period (the same plant, law and disturbance),
takes the largest |sigma| over a late window (after the reaching phase) and fits the slope of
log sup |sigma| against log Ts by least squares.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..engine.simulate import simulate


@dataclass(frozen=True)
class AccuracyOrder:
    Ts: np.ndarray          # sample periods [s]
    sup_sigma: np.ndarray   # largest |sigma| over the window, per period
    order: float            # least-squares slope of log sup |sigma| on log Ts

    def table(self, name: str = "sigma") -> str:
        rows = [f"{'Ts [s]':>10}  {'sup |' + name + '|':>16}"]
        rows += [f"{t:10.3g}  {s:16.4g}" for t, s in zip(self.Ts, self.sup_sigma)]
        return "\n".join(rows + [f"fitted order: {self.order:.3f}"])


def accuracy_order(plant, law, x0, sigma, Ts_list, *, t_final: float, t_window: float, **simulate_kw) -> AccuracyOrder:
    """Fit the order of ``sigma(result) -> array (nt,)`` over the late window ``t >= t_window``."""
    Ts = np.asarray(Ts_list, float)
    sup = np.empty(Ts.size)
    for i, h in enumerate(Ts):
        res = simulate(plant, law, x0, t_final=t_final, Ts=float(h), **simulate_kw)
        if not (res.status == 0).all():
            raise RuntimeError(f"the closed loop failed at Ts = {h:g}: {res.status}")
        sup[i] = np.max(np.abs(np.asarray(sigma(res))[res.t >= t_window]))
    order = float(np.polyfit(np.log(Ts), np.log(sup), 1)[0])
    return AccuracyOrder(Ts, sup, order)
