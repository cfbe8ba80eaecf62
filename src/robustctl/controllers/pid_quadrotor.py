"""Baseline for Chapter 4: PID per channel through the *nominal* quadrotor model.

Each channel is treated as the nominal double integrator qddot = v after inverting the
nominal input gain and cancelling nominal gravity (hover linearisation, gyroscopic terms
dropped):

    v_j = -kp_j e_j - kd_j edot_j - ki_j integral(e_j)          e = q - q_d
    u_j = (v_j + g0 [j == 0]) / g_o,j(x)

The integral advances with the engine's period; ``ki = 0`` gives PD. Tune kp, kd, ki on the
nominal model, e.g. with :func:`robustctl.analysis.lti.place_gain` on the triple integrator
(see :func:`pid_gains_by_placement`). Controller state z = integral of e (4).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._validate import positive_vector
from ..component import Vec
from ..plants.quadrotor import QuadrotorParams, gain
from .base import Controller


def init(t, y, r, c, z):
    for j in range(4):
        z[j] = 0.0


def step(t, Ts, y, r, c, z, u, znew):
    m, Jx, Jy, Jz, l, g0 = c.nominal.m, c.nominal.Jx, c.nominal.Jy, c.nominal.Jz, c.nominal.l, c.nominal.g0
    for j in range(4):
        e = y[j] - r[j]
        ed = y[4 + j] - r[4 + j]
        v = -c.kp[j] * e - c.kd[j] * ed - c.ki[j] * z[j]
        if j == 0:
            v += g0
        u[j] = v / gain(y, m, Jx, Jy, Jz, l, j)
        znew[j] = z[j] + Ts * e


@dataclass(frozen=True)
class PidQuadrotor(Controller):
    """PID (PD with ``ki = 0``) on the nominal quadrotor ``nominal``."""

    nominal: QuadrotorParams = QuadrotorParams()
    kp: Vec[4] = (12.0, 12.0, 12.0, 12.0)
    kd: Vec[4] = (6.0, 6.0, 6.0, 6.0)
    ki: Vec[4] = (8.0, 8.0, 8.0, 8.0)
    init = staticmethod(init)
    step = staticmethod(step)
    state_names: ClassVar[tuple] = ("Ie_z1", "Ie_phi", "Ie_theta", "Ie_psi")

    def __post_init__(self):
        positive_vector("kp", self.kp, 4)
        positive_vector("kd", self.kd, 4)
        positive_vector("ki", self.ki, 4, strict=False)     # 0 gives PD

    @property
    def nu(self) -> int:
        return 4

    @property
    def ny(self) -> int:
        return 8

    @property
    def nr(self) -> int:
        return 8


def pid_gains_by_placement(poles) -> tuple[float, float, float]:
    """(kp, kd, ki) placing the nominal channel [integral e, e, edot] (a triple integrator) at ``poles``
    with python-control (three poles; two poles give PD with ki = 0)."""
    from ..analysis.lti import place_gain
    poles = np.atleast_1d(np.asarray(poles, dtype=complex))
    if poles.size == 2:
        K = place_gain(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), poles).ravel()
        return float(K[0]), float(K[1]), 0.0
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    K = place_gain(A, np.array([[0.0], [0.0], [1.0]]), poles).ravel()
    return float(K[1]), float(K[2]), float(K[0])
