"""Implicit (backward-Euler) super-twisting on the sampled nominal model of each channel.

The super-twisting algorithm s' = -k1 |s|^(1/2) sgn(s) + v, v' = -k2 sgn(s), discretised by the
implicit Euler method as Brogliato, Polyakov & Efimov (2020) propose, with h = Ts:

    s_{k+1} = s_k + h (-k1 |s_{k+1}|^(1/2) sgn(s_{k+1}) + v_{k+1}),   v_{k+1} = v_k - h k2 lambda_{k+1},
    lambda_{k+1} in Sgn(s_{k+1})      (Sgn(0) = [-1, 1])

With w = s_k + h v_k this is s_{k+1} = w - h k1 |s_{k+1}|^(1/2) sgn(s_{k+1}) - h^2 k2 lambda, solved
exactly (:func:`implicit_sta_s`, :func:`implicit_sta_lambda`): if |w| <= h^2 k2, s_{k+1} = 0 and lambda = w / (h^2 k2); else
sgn(s_{k+1}) = sgn(w) and x = |s_{k+1}|^(1/2) is the positive root of the quadratic
x^2 + h k1 x - (|w| - h^2 k2) = 0.

As a control law on the channel q'' = a_q q + a_v q' + b u (the zero-order-hold model of
:mod:`.discrete_smc`), s = lam e + ed, the command u_k makes the predicted s_{k+1} equal the implicit
update: u_k = -k1 |s_{k+1}|^(1/2) sgn(s_{k+1}) + v_{k+1} for an integrator s' = u. Without a
disturbance s reaches 0 exactly in finitely many steps and stays there with a smooth command, at
any Ts. A disturbance d is unknown to the prediction: with ``residual=False`` (the scheme as
written) the loop ends with |s| about Ts |d| (order 1, like the implicit first-order law); with
``residual=True`` (default) the prediction adds the disturbance read from the last step's
prediction residual, (s_k - s_k^pred) / Ts, which leaves only its change over one step:
|s| = O(Ts^2 sup|d'|), the accuracy of the continuous algorithm's sampled form, without its chattering.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import positive_int, positive_vector
from ..component import Vec
from .discrete_smc import zoh_channel
from .smc_channels import Channels, check_channel_model, ref_entry


@njit(inline="always")
def implicit_sta_s(w, h, k1, k2):
    """s_{k+1} of the implicit super-twisting step from w = s_k + h v_k (see the module docstring)."""
    c = h * h * k2
    if abs(w) <= c:
        return 0.0
    b = h * k1
    rest = abs(w) - c
    x = 2.0 * rest / (b + math.sqrt(b * b + 4.0 * rest))        # positive root of x^2 + b x - rest, no cancellation
    return x * x if w > 0.0 else -(x * x)


@njit(inline="always")
def implicit_sta_lambda(w, h, k1, k2):
    """lambda_{k+1} in Sgn(s_{k+1}) of the same step: w / (h^2 k2) inside the band, sgn(w) outside."""
    c = h * h * k2
    if abs(w) <= c:
        return w / c if c > 0.0 else 0.0
    return 1.0 if w > 0.0 else -1.0


def init(t, y, r, c, z):
    n = c.n
    for j in range(n):
        z[j] = 0.0
        z[n + j] = c.lam[j] * (y[j] - ref_entry(r, j)) + (y[n + j] - ref_entry(r, n + j))    # s_0^pred = s_0


def step(t, Ts, y, r, c, z, u, znew):
    n = c.n
    m = np.empty(6)
    for j in range(n):
        qd, vd, ad = ref_entry(r, j), ref_entry(r, n + j), ref_entry(r, 2 * n + j)
        q, v = y[j], y[n + j]
        s = c.lam[j] * (q - qd) + (v - vd)
        dres = 0.0
        if c.residual:
            dres = (s - z[n + j]) / Ts                           # the disturbance seen over the last step
        x2 = z[j] + dres                                         # v + d of the continuous algorithm
        w = s + Ts * x2
        s1 = implicit_sta_s(w, Ts, c.k1[j], c.k2[j])
        lam1 = implicit_sta_lambda(w, Ts, c.k1[j], c.k2[j])
        target = s1 - Ts * dres                                  # what the nominal model must reach
        zoh_channel(c.a_q[j], c.a_v[j], c.b[j], Ts, m)
        qd1 = qd + Ts * vd + 0.5 * Ts * Ts * ad
        vd1 = vd + Ts * ad
        free = c.lam[j] * (m[0] * q + m[1] * v - qd1) + (m[2] * q + m[3] * v - vd1)
        g = c.lam[j] * m[4] + m[5]
        u[j] = (target - free) / g
        znew[j] = z[j] - Ts * c.k2[j] * lam1
        znew[n + j] = target


@dataclass(frozen=True)
class ImplicitSuperTwisting(Channels):
    """Implicit (backward-Euler) super-twisting per channel on the sampled nominal model.

    Per channel the nominal model is ``q'' = a_q q + a_v q' + b u`` (decoupled channels), discretised
    exactly at the engine's period Ts (as :class:`~robustctl.controllers.discrete_smc.DiscreteSMC`);
    ``y = [q (n), q' (n)]``, the reference none, ``[q_d, qd_d]`` or ``[q_d, qd_d, qdd_d]``; ``u`` (n).
    Controller state ``z = [v (n), s_pred (n)]``: the super-twisting integral and the predicted surface
    value at the next sample.

    Parameters
    ----------
    n : int
        Number of channels.
    lam : Vec["n"]
        Surface slope [1/s]; > 0.
    k1 : Vec["n"]
        Gain of the square-root term [units of s^(1/2) / s]; > 0.
    k2 : Vec["n"]
        Gain of the integrated sign term [units of s / s^2]; > 0.
    residual : bool
        Add the disturbance read from the last step's prediction residual to the prediction (default
        True); False: the implicit scheme on the nominal model alone.
    a_q, a_v, b : Vec["n"]
        The nominal channel model: a_q [1/s^2], a_v [1/s], b [units of q / s^2 per unit of u] (non-zero).

    Notes
    -----
    With ``h = Ts``, ``s = lam e + ed``, ``dres = (s_k - s_pred) / h`` (0 with ``residual=False``),
    ``w = s_k + h (v_k + dres)`` and ``(s+, lambda)`` the exact solution of
    ``s+ = w - h k1 |s+|^(1/2) sgn(s+) - h^2 k2 lambda``, ``lambda in Sgn(s+)``, the command makes the
    nominal one-step prediction equal ``s+ - h dres``; ``v_{k+1} = v_k - h k2 lambda``. Unperturbed, s
    reaches 0 to rounding in finitely many steps and the command is smooth from then on; with a
    disturbance, |s| is about ``Ts |d|`` without the residual and ``O(Ts^2 sup|d'|)`` with it. Compare
    the implicit first-order law, ``DiscreteSMC(reaching="implicit")``: exact without disturbance,
    ``Ts |d|`` with one. Implemented from the equations above; the papers' text was not consulted.

    References
    ----------
    Brogliato, Polyakov & Efimov (2020), "The implicit discretization of the super-twisting
    sliding-mode control algorithm", IEEE TAC 65(8); Acary & Brogliato (2010), Systems & Control
    Letters 59(5) (the implicit first-order law).

    Examples
    --------
    >>> from robustctl.controllers.implicit_super_twisting import ImplicitSuperTwisting, implicit_sta_s
    >>> law = ImplicitSuperTwisting(lam=2.0, k1=3.0, k2=4.0)
    >>> law.state_names
    ('v0', 's_pred0')
    >>> s1 = implicit_sta_s(1.0, 0.1, 3.0, 4.0)                     # s+ + 0.3 s+^(1/2) = 1 - 0.04
    >>> round(s1 + 0.3 * s1 ** 0.5, 12)
    0.96
    """

    lam: Vec["n"] = 1.0
    k1: Vec["n"] = 3.0
    k2: Vec["n"] = 4.0
    residual: bool = True
    a_q: Vec["n"] = 0.0
    a_v: Vec["n"] = 0.0
    b: Vec["n"] = 1.0
    init = staticmethod(init)
    step = staticmethod(step)

    def __post_init__(self):
        n = positive_int("n", self.n)
        for f in ("lam", "k1", "k2"):
            positive_vector(f, getattr(self, f), n)
        check_channel_model(self, n)

    @property
    def state_names(self):
        return tuple([f"v{j}" for j in range(self.n)] + [f"s_pred{j}" for j in range(self.n)])

    def sigma(self, e, ed) -> np.ndarray:
        """s = lam e + ed."""
        return np.asarray(self.lam) * np.asarray(e, float) + np.asarray(ed, float)
