"""The two-link arm against two independent checks: energy conservation and the inverse dynamics."""
import numpy as np

import robustctl as rc
from robustctl.controllers.constant import ConstantControl
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.plants.two_link_arm import TwoLinkArm


def test_energy_is_conserved_without_input():
    arm = TwoLinkArm(m1=1.2, m2=0.8, l1=1.0, l2=0.7)
    res = rc.simulate(arm, ConstantControl(value=(0.0, 0.0)), [0.3, 1.0, 0.5, -1.0], t_final=5.0, Ts=1e-3, substeps=4)
    E = arm.energy(res.x[0])
    assert np.max(np.abs(E - E[0])) <= 1e-8 * np.max(np.abs(E))


def test_accelerations_satisfy_the_inverse_dynamics():
    """M(q) q'' + c + g = u at random states, with M, c, g written out independently here."""
    arm = TwoLinkArm(m1=1.2, m2=0.8, l1=1.0, l2=0.7)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, u = rng.normal(size=4), rng.normal(size=2)
        a = arm.rhs(0.0, x, u)[2:]
        q1, q2, w1, w2 = x
        m1, m2, l1, l2, g = arm.m1, arm.m2, arm.l1, arm.l2, arm.g0
        M = arm.inertia(q2)
        c = m2 * l1 * l2 * np.sin(q2) * np.array([-(2 * w1 * w2 + w2 ** 2), w1 ** 2])
        G = np.array([(m1 + m2) * g * l1 * np.cos(q1) + m2 * g * l2 * np.cos(q1 + q2), m2 * g * l2 * np.cos(q1 + q2)])
        np.testing.assert_allclose(M @ a + c + G, u, atol=1e-12)


def test_a_composed_law_regulates_the_arm_on_its_nominal_inertia():
    """Gravity and coupling are unknown to the law (B = M(0)^-1 only): the boundary layer leaves a gravity
    offset of about phi |g| / (k lam), super-twisting removes it."""
    arm = TwoLinkArm()
    true = arm.perturbed(np.random.default_rng(1))
    x0 = [0.5, -0.5, 0.0, 0.0]
    bl = ComposedSMC(n=2, lam=5.0, k=40.0, reaching="saturation", phi=0.2, **arm.channel_model())
    sta = ComposedSMC(n=2, lam=5.0, k=20.0, k2=200.0, reaching="super-twisting", **arm.channel_model())
    e_bl = np.max(np.abs(rc.simulate(true, bl, x0, t_final=4.0, Ts=1e-3).x[0, -500:, :2]))
    r = rc.simulate(true, sta, x0, t_final=4.0, Ts=1e-3)
    e_sta = np.max(np.abs(r.x[0, -500:, :2]))
    assert (r.status == 0).all() and 1e-3 < e_bl < 0.05 and e_sta < 1e-4, (e_bl, e_sta)
