"""Checks for self-reconfigurable SMC (Chapter 6).

* :func:`check_condition`: the sufficient condition (6.23), abs(G b M0) > abs(G f) + lambda + delta,
  evaluated along a trajectory per channel: where it holds, its margin, where it fails.
* :func:`sampling_check`: with a sampled sgn, a channel moves sigma_tilde by about
  abs(G b M0) Ts per period; when that exceeds eps (the spacing of the manifolds) it can
  jump over them between samples and never slide. Returns the ratio and warns.
* :func:`quadrotor_terms` / :func:`scalar_terms`: G b and G f along a simulated run.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._validate import positive


@dataclass(frozen=True)
class ConditionCheck:
    t: np.ndarray
    margin: np.ndarray            # (T, n): abs(G b M0) - abs(G f) - lambda - delta
    holds: np.ndarray             # (T, n)
    fraction: np.ndarray          # (n,) fraction of the time it holds
    min_margin: np.ndarray        # (n,)
    first_fail: np.ndarray        # (n,) first time it fails (NaN: never)

    def summary(self, names=None) -> str:
        names = names or [f"ch{j}" for j in range(self.fraction.size)]
        return "; ".join(f"{nm}: holds {100 * f:.1f} % of the time, min margin {m:+.3g}"
                         + ("" if np.isnan(ff) else f", first fails at {ff:.3g} s")
                         for nm, f, m, ff in zip(names, self.fraction, self.min_margin, self.first_fail))


def check_condition(t, Gb, Gf, M0, lam, *, delta: float = 0.0) -> ConditionCheck:
    """(6.23) on samples: ``Gb``, ``Gf`` (T, n) along the run, ``M0`` (n,) or (T, n), ``lam`` (n,)."""
    t = np.asarray(t, float)
    Gb = np.asarray(Gb, float).reshape(t.size, -1)
    Gf = np.asarray(Gf, float).reshape(t.size, -1)
    margin = np.abs(Gb * np.asarray(M0, float)) - np.abs(Gf) - np.asarray(lam, float) - positive("delta", delta,
                                                                                                  strict=False)
    holds = margin > 0
    first = np.array([t[np.argmax(~h)] if (~h).any() else np.nan for h in holds.T])
    return ConditionCheck(t, margin, holds, holds.mean(0), np.nanmin(margin, 0), first)


def sampling_check(Gb_max, M0, Ts: float, eps, *, warn: bool = True, names=None) -> np.ndarray:
    """Ratio abs(G b M0) Ts / eps per channel (> 1: the law can skip manifolds between samples)."""
    ratio = np.abs(np.asarray(Gb_max, float) * np.asarray(M0, float)) * positive("Ts", Ts) / np.asarray(eps, float)
    ratio = np.atleast_1d(ratio)
    if warn and np.any(ratio > 1.0):
        names = names or [f"ch{j}" for j in range(ratio.size)]
        bad = ", ".join(f"{n} ({r:.2g})" for n, r in zip(names, ratio) if r > 1.0)
        warnings.warn(f"SR-SMC sampling too coarse: abs(G b M0) Ts / eps > 1 for {bad}; the law can jump over the "
                      "manifolds between samples and not slide. Fix: shorten Ts, widen eps or lower M0",
                      RuntimeWarning, stacklevel=2)
    return ratio


def quadrotor_terms(res, plant, law, i: int = 0):
    """(G b, G f) along sample ``i`` of a quadrotor run under per-channel surface sigma = c e + d edot:
    sigma_dot = c edot + d (f + g u - qddot_d) (the disturbance is left out: it is unknown to the check)."""
    x, r, t = res.x[i], res.r[i], res.t
    q, qd = x[:, :4], x[:, 4:]
    qdd_d = np.gradient(r[:, 4:], t, axis=0, edge_order=2)
    c, d = np.asarray(law.c), np.asarray(law.d)
    Gb = d * plant.input_gain(q, t)
    Gf = c * (qd - r[:, 4:]) + d * (plant.drift(q, qd) - qdd_d)
    return Gb, Gf


def scalar_terms(res, plant, law, i: int = 0):
    """(G b, G f) along sample ``i`` of a first-order scalar run, sigma = c (x - x_d)."""
    t, x = res.t, res.x[i, :, 0]
    xd = res.r[i, :, 0] if res.r.shape[2] else np.zeros_like(x)
    c = float(law.c[0])
    return (c * plant.gain(t, x))[:, None], (c * (plant.drift(t, x) - np.gradient(xd, t)))[:, None]
