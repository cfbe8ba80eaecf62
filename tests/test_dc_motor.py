"""The DC motor with friction against its closed-form solution, and its nominal/true split."""
import numpy as np

import robustctl as rc
from robustctl.controllers.constant import ConstantControl
from robustctl.plants.dc_motor import DCMotorFriction


def test_constant_current_matches_the_closed_form():
    """omega > 0 throughout: omega(t) = w_ss + (w0 - w_ss) exp(-b t / J), w_ss = (Kt i - Tc) / b; theta its integral."""
    m = DCMotorFriction(J=0.01, Kt=0.05, b=0.002, Tc=0.02)
    i, w0 = 1.0, 2.0
    res = rc.simulate(m, ConstantControl(value=(i,)), [0.0, w0], t_final=2.0, Ts=1e-3)
    tau, wss = m.J / m.b, (m.Kt * i - m.Tc) / m.b
    w = wss + (w0 - wss) * np.exp(-res.t / tau)
    th = wss * res.t + (w0 - wss) * tau * (1 - np.exp(-res.t / tau))
    np.testing.assert_allclose(res.x[0, :, 1], w, rtol=1e-10)
    np.testing.assert_allclose(res.x[0, :, 0], th, rtol=1e-10, atol=1e-12)


def test_coulomb_friction_holds_a_motor_below_breakaway():
    """|Kt i| < Tc from rest: the motor sticks; the RK4 steps leave |omega| within one step of the
    friction deceleration, (Tc / J) Ts (the sgn in the plant makes sticking a chatter at that size)."""
    m = DCMotorFriction()
    res = rc.simulate(m, ConstantControl(value=(0.3,)), [0.0, 0.0], t_final=0.5, Ts=1e-3)   # Kt i = 0.015 < 0.02
    assert np.max(np.abs(res.x[0, :, 1])) < 0.02 / m.J * 1e-3 * 1.01      # at most one step of friction


def test_nominal_channel_model_and_perturbation():
    m = DCMotorFriction()
    cm = m.channel_model()
    assert cm["b"] == m.Kt / m.J and cm["a_v"] == -m.b / m.J
    p = m.perturbed(np.random.default_rng(0))
    for f in ("J", "Kt", "b", "Tc"):
        assert 0.7 <= getattr(p, f) / getattr(m, f) <= 1.3
