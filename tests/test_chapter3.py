"""Chapter 3: the cart-pole plant, the sequential SMC law and the general method it instantiates."""
import numpy as np
import pytest

import robustctl as rc
from robustctl.analysis.linearization import jacobian
from robustctl.controllers.sequential_smc import cartpole_instance
from robustctl.controllers.sequential_smc_cartpole import SequentialSmcCartPole
from robustctl.errors import ParameterError
from robustctl.plants.cartpole import CartPole, CartPoleParams


def test_general_method_gives_the_cartpole_control():
    law = SequentialSmcCartPole()
    gen = cartpole_instance(law)
    rng = np.random.default_rng(1)
    for x in rng.normal(size=(200, 4)) * [2.0, 1.0, 0.4, 1.0]:
        u, _ = law.step_once(law.initial_state(0.0, x), 0.0, x, None, 1e-3)
        ug, guard = gen.control(x[:2], x[2:])
        assert not guard and ug == pytest.approx(u[0], rel=1e-7, abs=1e-10)


def test_equivalent_control_gives_g_tan_theta_star():
    gen = cartpole_instance(SequentialSmcCartPole())
    for x1 in ([0.7, 0.3], [-3.0, 1.0], [0.0, 0.0]):
        ts = gen.x2_star(np.array(x1))[0]
        assert gen.reduced_dynamics(x1)[1] == pytest.approx(9.8 * np.tan(ts), abs=1e-12)


def test_guard_is_counted():
    """Near theta = 90 deg, gamma = b22 + k b11 sech^2(sigma) crosses zero: the guard (3.31) takes over."""
    law = SequentialSmcCartPole(delta=0.5)
    x = [0.0, 0.0, np.radians(88.0), 0.0]
    u, z = law.step_once(law.initial_state(0.0, x), 0.0, x, None, 1e-3)
    assert u[0] == 0.5 and z[0] == 1.0
    assert cartpole_instance(law).control(x[:2], x[2:]) == (0.5, True)


def test_linearisation_matches_the_plant():
    plant = CartPole()
    A, B = plant.linearized()
    def f(x):
        x = np.asarray(x, float)
        rows = [plant.rhs(0.0, xi, 0.0) for xi in x.reshape(-1, 4)]
        return np.asarray(rows).reshape(x.shape)
    assert np.allclose(A, jacobian(f, np.zeros(4)), atol=1e-7)
    dx = plant.rhs(0.0, np.zeros(4), 1.0)
    assert np.allclose(dx, B[:, 0])


def test_scaled_params_and_validation():
    p = CartPoleParams().scaled(1.3, 0.7, 1.0)
    assert (p.M, p.m, p.l) == pytest.approx((0.65, 0.14, 0.3))
    with pytest.raises(ParameterError, match="`l`"):
        CartPoleParams(l=-0.3)
    with pytest.raises(ParameterError, match="`M1`"):
        SequentialSmcCartPole(M1=0.0)


def test_theta_star_bounded_and_run_guard_free():
    law = SequentialSmcCartPole()
    x0 = [0.725, 0.715, np.radians(-3.61), np.radians(-11.75)]
    res = rc.simulate(CartPole(), law, x0, t_final=5.0, Ts=1e-3)
    assert np.max(np.abs(law.theta_star(res.x[0]))) <= law.k
    assert res.z[0, -1, 0] == 0.0
