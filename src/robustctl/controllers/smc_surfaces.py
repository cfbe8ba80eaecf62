"""Sliding surfaces of :class:`~robustctl.controllers.composed_smc.ComposedSMC`, one channel at a time.

Channel error e = q - q_d, its rate ed = qdot - qd_d and (integral surface) its integral ie.
Each surface is sigma(e, ed, ie) and the *equivalent* error acceleration eddot_eq(e, ed, ie)
that keeps sigma constant (sigma-dot = 0 for the linear, integral, terminal and fast terminal
surfaces, whose sigma-dot = eddot - eddot_eq; the nonsingular terminal surface has
sigma-dot = (gamma / beta) |ed|^(gamma - 1) (eddot - eddot_eq)):

=========================  ==========================================  =================================================
surface                    sigma                                       eddot_eq
=========================  ==========================================  =================================================
LINEAR                     ed + lam e                                  -lam ed
INTEGRAL (PI surface)      ed + lam e + ki ie,   ie' = e               -lam ed - ki e
TERMINAL (Zak 1988;        ed + beta |e|^gamma sgn e,  0 < gamma < 1   -beta gamma |e|^(gamma-1) ed
Man-Paplinski-Wu 1994)
NONSINGULAR_TERMINAL       e + |ed|^gamma sgn(ed) / beta,              -(beta / gamma) |ed|^(2-gamma) sgn ed
(Feng-Yu-Man 2002)         1 < gamma < 2
FAST_TERMINAL              ed + lam e + beta |e|^gamma sgn e           -lam ed - beta gamma |e|^(gamma-1) ed
(Yu-Man 2002)
=========================  ==========================================  =================================================

The terminal and fast terminal eddot_eq are singular at e = 0 with ed != 0 (the known defect of
the terminal surface, which the nonsingular one removes): |e| is floored at ``e_min`` there.
"""
from __future__ import annotations

from enum import IntEnum

from numba import njit


class Surface(IntEnum):
    """The sliding surface: ``"linear"``, ``"integral"``, ``"terminal"``, ``"nonsingular-terminal"``, ``"fast-terminal"``."""

    LINEAR = 0
    INTEGRAL = 1
    TERMINAL = 2
    NONSINGULAR_TERMINAL = 3
    FAST_TERMINAL = 4


@njit(inline="always")
def sgn(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(inline="always")
def sig_pow(x, g):
    """|x|^g sgn(x) (0 at x = 0)."""
    if x == 0.0:
        return 0.0
    return abs(x) ** g * sgn(x)


@njit(inline="always")
def surface_sigma(kind, e, ed, ie, lam, ki, beta, gamma):
    if kind == Surface.LINEAR:
        return ed + lam * e
    if kind == Surface.INTEGRAL:
        return ed + lam * e + ki * ie
    if kind == Surface.TERMINAL:
        return ed + beta * sig_pow(e, gamma)
    if kind == Surface.NONSINGULAR_TERMINAL:
        return e + sig_pow(ed, gamma) / beta
    return ed + lam * e + beta * sig_pow(e, gamma)


@njit(inline="always")
def terminal_rate(e, ed, beta, gamma, e_min):
    """d/dt (beta |e|^gamma sgn e) = beta gamma |e|^(gamma - 1) ed, with |e| floored at e_min."""
    a = max(abs(e), e_min)
    return beta * gamma * a ** (gamma - 1.0) * ed


@njit(inline="always")
def surface_eddot_eq(kind, e, ed, ie, lam, ki, beta, gamma, e_min):
    if kind == Surface.LINEAR:
        return -lam * ed
    if kind == Surface.INTEGRAL:
        return -lam * ed - ki * e
    if kind == Surface.TERMINAL:
        return -terminal_rate(e, ed, beta, gamma, e_min)
    if kind == Surface.NONSINGULAR_TERMINAL:
        return -(beta / gamma) * sig_pow(ed, 2.0 - gamma)
    return -lam * ed - terminal_rate(e, ed, beta, gamma, e_min)
