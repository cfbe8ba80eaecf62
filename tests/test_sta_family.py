"""Continuous twisting, generalized super-twisting, implicit super-twisting and the implicit Levant
differentiator (issue 33, parts 3 and 6): each published property measured.

Plants reused across the file (one kernel each): the double integrator x'' = u + d with
d = 0.5 sin 2t (|d'| <= 1), and for the generalized super-twisting a double integrator with an
unknown drift delta (x' + lam x) = delta sigma that the laws do not model."""
import math
import shutil

import numpy as np
import pytest

import robustctl as rc
from robustctl.analysis.accuracy_order import accuracy_orders
from robustctl.analysis.gsta_lyapunov import gsta_lyapunov
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.controllers.constant import ConstantControl
from robustctl.controllers.continuous_twisting import ContinuousTwisting, continuous_twisting_gains
from robustctl.controllers.generalized_super_twisting import GeneralizedSuperTwisting
from robustctl.controllers.implicit_super_twisting import ImplicitSuperTwisting, implicit_sta_lambda, implicit_sta_s
from robustctl.controllers.observed import observed
from robustctl.disturbances.sines import SumOfSines
from robustctl.errors import ParameterError
from robustctl.estimators.implicit_levant import ImplicitLevantDifferentiator
from robustctl.estimators.levant import LevantDifferentiator
from robustctl.plants.double_integrator import DoubleIntegrator
from robustctl.plants.linear import LinearPlant

from test_toolbox_formulas import rec

DIST = SumOfSines(amplitude=[[0.5]], omega=[[2.0]])                 # |d| <= 0.5, |d'| <= 1
ZERO = SumOfSines(amplitude=[[0.0]], omega=[[2.0]])                 # the same kernel, no disturbance
gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")

# two coupled channels for the formula tests (non-identity B, drift, a reference with qdd_d)
BN = np.array([[2.0, 0.4], [-0.3, 1.5]])
AQ, AV = np.array([[0.7, -0.2], [0.1, 0.3]]), np.array([[-0.4, 0.0], [0.2, 0.6]])


def sg(x, a):
    return math.copysign(abs(x) ** a, x) if x != 0 else 0.0


def random_points(seed, k=30):
    rng = np.random.default_rng(seed)
    for _ in range(k):
        yield rng.normal(0, 0.5, 4), rng.normal(0, 0.5, 6), rng.normal(0, 1, 2)


def replays_in_c(law, res, tmp_path, Ts, ny=None):
    from robustctl.codegen.harness import build, replay
    n = res.t.size - 1
    U = replay(build(law, tmp_path, Ts=Ts, ny=ny, nr=0), res.x[0, :n], np.zeros((n, 0)))
    return np.max(np.abs(U - res.u[0, :n])) <= 1e-12 * np.max(np.abs(res.u[0, :n]))


# ------------------------------------------------------------------ continuous twisting
CTA = ContinuousTwisting(**continuous_twisting_gains(1.5))          # k1 = 32.8, k2 = 18.4, k3 = 3.45, k4 = 1.65


def test_cta_step_is_the_formula():
    """u = B^-1 (qdd_d - k1 |e|^(1/3) sgn e - k2 |ed|^(1/2) sgn ed + eta - drift), eta+ = eta - Ts (k3 sgn e + k4 sgn ed)."""
    law = ContinuousTwisting(n=2, A_q=AQ, A_v=AV, B_nominal=BN, k1=(7.0, 5.0), k2=(3.0, 4.5), k3=(2.3, 3.1),
                             k4=(1.1, 0.7))
    k1, k2, k3, k4, Ts = np.array([7.0, 5.0]), np.array([3.0, 4.5]), np.array([2.3, 3.1]), np.array([1.1, 0.7]), 1e-3
    for y, r, eta in random_points(3):
        e, ed = y[:2] - r[:2], y[2:] - r[2:4]
        w = [-k1[j] * sg(e[j], 1 / 3) - k2[j] * sg(ed[j], 0.5) + eta[j] for j in range(2)]
        u, zn = law.step_once(eta, 0.0, y, r, Ts)
        np.testing.assert_allclose(u, np.linalg.solve(BN, r[4:] + w - AQ @ y[:2] - AV @ y[2:]), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(zn, eta - Ts * (k3 * np.sign(e) + k4 * np.sign(ed)), rtol=1e-13, atol=1e-15)


def test_cta_converges_in_finite_time_with_accuracy_orders_3_2_1():
    """x1' = x2, x2' = u + d, |d'| <= 1, the papers' gains for L = 1.5: x1 enters 1e-6 for good at 0.83 s; over
    Ts = 1e-4 ... 1e-3 the late sup of |x1|, |x2|, |eta + d| fits the orders 3.00, 2.00, 1.00 (1.0e-10 ... 9.9e-8,
    2.2e-6 ... 2.2e-4, 6.1e-3 ... 6.0e-2): a third-order sliding mode with a continuous command."""
    def outputs(res):
        Ts = res.t[1] - res.t[0]
        return [res.x[0, :, 0], res.x[0, :, 1], res.z[0, :, 0] + 0.5 * np.sin(2.0 * (res.t + Ts))]
    orders = accuracy_orders(DoubleIntegrator(), CTA, [1.0, -0.5], outputs, [1e-4, 2e-4, 5e-4, 1e-3], t_final=8.0,
                             t_window=5.0, disturbance=DIST)
    for a, want in zip(orders, (3.0, 2.0, 1.0)):
        assert abs(a.order - want) <= 0.1 * want, (a.order, want)
    assert orders[0].sup_sigma[0] < 1e-9 and orders[1].sup_sigma[0] < 1e-5
    res = rc.simulate(DoubleIntegrator(), CTA, [1.0, -0.5], t_final=3.0, Ts=1e-4, disturbance=DIST)
    x1 = np.abs(res.x[0, :, 0])
    i = np.flatnonzero(x1 >= 1e-6)[-1] + 1                             # from here on |x1| < 1e-6
    assert 0.5 < res.t[i] < 1.0
    res = rc.simulate(DoubleIntegrator(), CTA, [1.0, -0.5], t_final=8.0, Ts=1e-4, disturbance=DIST)
    assert np.max(np.abs(np.diff(res.u[0, res.t >= 5.0, 0]))) < 0.1     # continuous: late steps 0.065 at most


def test_cta_with_too_small_integral_gains_loses_the_third_order_accuracy():
    """k3 = 0.3, k4 = 0.1 (k3 + k4 < sup|d'| = 1): eta cannot follow -d, and the late sup |x1| is 2.8e-6 at
    Ts = 1e-3 and 1.5e-6 at 1e-4 (ratio 1.9 for a decade, where the papers' gains give 1e3 and 1.0e-10)."""
    weak = ContinuousTwisting(k1=CTA.k1, k2=CTA.k2, k3=0.3, k4=0.1)
    late = []
    for Ts in (1e-3, 1e-4):
        res = rc.simulate(DoubleIntegrator(), weak, [1.0, -0.5], t_final=8.0, Ts=Ts, disturbance=DIST)
        late.append(np.abs(res.x[0, res.t >= 5.0, 0]).max())
    assert late[1] > 1e-7 and late[0] / late[1] < 4


@pytest.mark.parametrize("kw, field", [(dict(k1=0.0), "k1"), (dict(k2=-1.0), "k2"), (dict(k4=float("nan")), "k4"),
                                       (dict(k3=1.0, k4=2.0), "k3"), (dict(B_nominal=((0.0,),)), "B_nominal")])
def test_cta_refuses_bad_parameters_by_name(kw, field):
    with pytest.raises(ParameterError, match=f"`{field}`"):
        ContinuousTwisting(**kw)
    with pytest.raises(ParameterError, match="`L`"):
        continuous_twisting_gains(0.0)


# ------------------------------------------------------------------ generalized super-twisting
LAM, DELTA = 2.0, 1.5
DRIFT = LinearPlant(A=[[0.0, 1.0], [DELTA * LAM, DELTA]], B=[[0.0], [1.0]])   # sigma' = u + delta sigma + d
DRIFT_D = SumOfSines(amplitude=((0.0,), (0.5,)), omega=((2.0,), (2.0,)))


def gsta(mu1=1.0, mu2=1.0):
    return GeneralizedSuperTwisting(lam=LAM, k1=3.0, k2=4.0, mu1=mu1, mu2=mu2)


def test_gsta_step_is_the_formula():
    """u = B^-1 (qdd_d - lam ed - k1 phi1 + v - drift), v+ = v - Ts k2 phi2 with Moreno's phi1, phi2 (phi2 = phi1' phi1)."""
    k1, k2, m1, m2, lam, Ts = np.array([3.0, 5.0]), np.array([4.0, 2.5]), np.array([1.3, 0.8]), np.array([0.7, 1.9]), \
        np.array([2.0, 3.0]), 1e-3
    law = GeneralizedSuperTwisting(n=2, A_q=AQ, A_v=AV, B_nominal=BN, lam=lam, k1=k1, k2=k2, mu1=m1, mu2=m2)
    for y, r, v in random_points(4):
        s = (y[2:] - r[2:4]) + lam * (y[:2] - r[:2])
        phi1 = np.array([m1[j] * sg(s[j], 0.5) + m2[j] * s[j] for j in range(2)])
        dphi1 = m1 / (2 * np.sqrt(np.abs(s))) + m2
        phi2 = m1 ** 2 / 2 * np.sign(s) + 1.5 * m1 * m2 * np.array([sg(x, 0.5) for x in s]) + m2 ** 2 * s
        np.testing.assert_allclose(phi2, dphi1 * phi1, rtol=1e-12)                      # phi2 = phi1' phi1
        u, vn = law.step_once(v, 0.0, y, r, Ts)
        want = np.linalg.solve(BN, r[4:] - lam * (y[2:] - r[2:4]) - k1 * phi1 + v - AQ @ y[:2] - AV @ y[2:])
        np.testing.assert_allclose(u, want, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(vn, v - Ts * k2 * phi2, rtol=1e-13, atol=1e-15)


def test_gsta_with_mu2_zero_is_the_super_twisting():
    """mu2 = 0, mu1 = 1: the closed loop of ComposedSMC(k = k1, k2 = k2 / 2) bit for bit (state and command over
    10^4 samples); mu1 = 1.7: its step equals ComposedSMC(k = k1 mu1, k2 = k2 mu1^2 / 2) to 1e-12."""
    sta = ComposedSMC(lam=LAM, reaching="super-twisting", k=3.0, k2=2.0)
    a = rc.simulate(DRIFT, gsta(mu2=0.0), [0.25, 0.0], t_final=1.0, Ts=1e-4, disturbance=DRIFT_D)
    b = rc.simulate(DRIFT, sta, [0.25, 0.0], t_final=1.0, Ts=1e-4, disturbance=DRIFT_D)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.z[..., 0], b.z[..., 1])
    one, ref = gsta(mu1=1.7, mu2=0.0), ComposedSMC(lam=LAM, reaching="super-twisting", k=3.0 * 1.7, k2=2.0 * 1.7 ** 2)
    rng = np.random.default_rng(8)
    for _ in range(20):
        y, v = rng.normal(0, 0.5, 2), rng.normal(0, 1, 1)
        u1, z1 = one.step_once(v, 0.0, y, None, 1e-3)
        u2, z2 = ref.step_once(np.r_[0.0, v], 0.0, y, None, 1e-3)
        np.testing.assert_allclose(u1, u2, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(z1, z2[1:], rtol=1e-12, atol=1e-15)


def test_gsta_lyapunov_corners_and_refusals():
    """The P found makes A^T P + P A <= -q I at the four corners of the perturbation box and at 200 random points
    inside; a perturbation growing linearly in s has no such P without the linear term (mu2 = 0)."""
    ck = gsta_lyapunov(3.0, 4.0, 1.0, 1.0, 1.0, DELTA)
    assert ck.lyapunov and ck.q > 0
    np.testing.assert_allclose(sorted({(A[0, 0], A[1, 0]) for A in ck.corners}),
                               [(-4.5, -6.0), (-4.5, -2.0), (-1.5, -6.0), (-1.5, -2.0)])   # theta1 +- 1.5, theta2 +- 2
    rng = np.random.default_rng(1)
    for t1, t2 in rng.uniform(-1, 1, (200, 2)):
        A = np.array([[-3.0 + 1.5 * t1, 1.0], [-4.0 + 2.0 * t2, 0.0]])
        assert np.linalg.eigvalsh(A.T @ ck.P + ck.P @ A)[-1] <= -ck.q * (1 - 1e-9)
    assert not gsta_lyapunov(3.0, 4.0, 1.0, 0.0, 1.0, DELTA).lyapunov
    assert gsta_lyapunov(3.0, 4.0, 1.0, 0.0, 1.0, DELTA).convergence_time(1.0, 0.0) == np.inf
    with pytest.raises(ParameterError, match="`mu1`"):
        gsta_lyapunov(3.0, 4.0, 0.0, 1.0, 1.0)


@pytest.mark.parametrize("kw, field", [(dict(mu2=-0.5), "mu2"), (dict(mu1=0.0), "mu1"), (dict(k2=float("nan")), "k2"),
                                       (dict(lam=0.0), "lam")])
def test_gsta_refuses_bad_parameters_by_name(kw, field):
    with pytest.raises(ParameterError, match=f"`{field}`"):
        GeneralizedSuperTwisting(**kw)


def test_gsta_rejects_a_perturbation_growing_linearly_in_sigma_where_the_sta_diverges():
    """sigma' = -k1 phi1 + v + delta sigma + d, delta = 1.5 unknown to the law, |d'| <= 1 (k1 = 3, k2 = 4): the GSTA
    (mu1 = mu2 = 1) enters |sigma| <= 1e-4 for good from sigma0 = 0.5, 4, 8 and 50 after 0.56, 1.43, 1.91 and 3.48 s,
    within Moreno's bound (19.6, 41.1, 50.1, 76.4 s); the STA with the same gains (mu2 = 0) needs 0.61 and 4.95 s from
    0.5 and 4 and diverges from 8 (|sigma| = 1e6 at 10 s: -k1 |sigma|^(1/2) cannot dominate delta sigma far from 0)."""
    ck = gsta_lyapunov(3.0, 4.0, 1.0, 1.0, 1.0, DELTA)
    sta = ComposedSMC(lam=LAM, reaching="super-twisting", k=3.0, k2=2.0)
    reach = {}
    for s0 in (0.5, 4.0, 8.0, 50.0):
        for name, law in (("gsta", gsta()), ("sta", sta)):
            if name == "sta" and s0 == 50.0:
                continue
            res = rc.simulate(DRIFT, law, [s0 / LAM, 0.0], t_final=10.0, Ts=1e-4, disturbance=DRIFT_D)
            s = res.x[0, :, 1] + LAM * res.x[0, :, 0]
            out = np.flatnonzero(~(np.abs(s) <= 1e-4))                   # NaN counts as out
            reach[name, s0] = (res.t[out[-1] + 1] if out[-1] + 1 < s.size else np.inf, s)
        T = ck.convergence_time(s0, 0.0)
        assert reach["gsta", s0][0] <= T, (s0, reach["gsta", s0][0], T)
    assert reach["gsta", 0.5][0] < 0.95 * reach["sta", 0.5][0] and reach["gsta", 4.0][0] < 0.35 * reach["sta", 4.0][0]
    assert reach["sta", 8.0][0] == np.inf and np.nanmax(np.abs(reach["sta", 8.0][1])) > 1e3
    assert np.abs(reach["gsta", 8.0][1][-1]) < 1e-6


# ------------------------------------------------------------------ implicit super-twisting
def test_implicit_sta_step_solves_the_backward_euler_inclusion():
    """s+ = w - h k1 |s+|^(1/2) sgn s+ - h^2 k2 lambda, lambda in Sgn(s+), at 400 random w (both branches), to 1e-13."""
    rng = np.random.default_rng(6)
    h, k1, k2 = 0.05, 3.0, 4.0
    inside = 0
    for w in np.r_[rng.normal(0, 0.02, 200), rng.normal(0, 2.0, 200), 0.0]:
        s1, lam = implicit_sta_s(w, h, k1, k2), implicit_sta_lambda(w, h, k1, k2)
        assert abs(s1 + h * k1 * sg(s1, 0.5) + h * h * k2 * lam - w) <= 1e-13 * max(1.0, abs(w))
        assert -1.0 <= lam <= 1.0 and (s1 == 0.0 or lam == np.sign(s1)) and np.sign(s1) in (0.0, np.sign(w))
        inside += s1 == 0.0
    assert 50 < inside < 350


def implicit_runs(Ts, d, **kw):
    law = ImplicitSuperTwisting(lam=2.0, k1=3.0, k2=4.0, **kw)
    res = rc.simulate(DoubleIntegrator(), law, [1.0, 0.0], t_final=20.0, Ts=Ts, disturbance=d)
    return res, law.sigma(res.x[0, :, 0], res.x[0, :, 1])


def test_implicit_sta_reaches_zero_exactly_where_the_explicit_one_chatters():
    """Ts = 0.05, lam = 2, k1 = 3, k2 = 4, no disturbance: the implicit law's s is exactly the scheme's s+ at every
    sample (1e-12), reaches |s| < 1e-12 and stays, and its command never switches direction after that; the explicit
    super-twisting (ComposedSMC, same gains) chatters with late sup |s| = 6.0e-3 (about 0.6 k2 Ts^2) and a command
    that reverses every other sample."""
    Ts = 0.05
    res, s = implicit_runs(Ts, ZERO)
    v = np.r_[0.0, res.z[0, :-1, 0]]
    want = [implicit_sta_s(s[k] + Ts * v[k], Ts, 3.0, 4.0) for k in range(s.size - 1)]
    np.testing.assert_allclose(s[1:], want, rtol=0, atol=1e-12)
    i = np.flatnonzero(np.abs(s) >= 1e-12)[-1] + 1                     # from here on |s| < 1e-12
    assert res.t[i] < 5.0
    du = np.diff(res.u[0, i + 1:-1, 0])
    du = du[np.abs(du) > 1e-12]
    assert np.all(np.sign(du) == np.sign(du[0]))
    explicit = ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=4.0)
    er = rc.simulate(DoubleIntegrator(), explicit, [1.0, 0.0], t_final=20.0, Ts=Ts, disturbance=ZERO)
    se = explicit.sigma(er.x[0, :, 0], er.x[0, :, 1])[er.t >= 10]
    assert 1e-3 < np.abs(se).max() < 4.0 * Ts ** 2 * 4.0
    due = np.diff(er.u[0, er.t >= 10, 0][:-1])
    assert np.mean(np.sign(due[1:]) != np.sign(due[:-1])) > 0.4


def test_implicit_sta_accuracy_under_a_disturbance():
    """d = 0.5 sin 2t (|d'| <= 1), late sup |s|: with the residual, 1.1e-2, 2.6e-3, 4.1e-4, 1.0e-4 at Ts = 0.1, 0.05,
    0.02, 0.01 (order 2, within 1.2 Ts^2 sup|d'|); without it, Ts sup|d| (0.0549 ... 0.00505, order 1), as the
    implicit first-order law; the explicit super-twisting 1.38e-2 at Ts = 0.05."""
    Tss = [0.1, 0.05, 0.02, 0.01]
    with_r = [np.abs(s[res.t >= 10]).max() for res, s in (implicit_runs(Ts, DIST) for Ts in Tss)]
    without = [np.abs(s[res.t >= 10]).max() for res, s in (implicit_runs(Ts, DIST, residual=False) for Ts in Tss)]
    p2 = np.polyfit(np.log(Tss), np.log(with_r), 1)[0]
    p1 = np.polyfit(np.log(Tss), np.log(without), 1)[0]
    assert 1.8 <= p2 <= 2.2 and 0.9 <= p1 <= 1.1, (p2, p1)
    assert all(a <= 1.2 * Ts ** 2 * 1.0 for a, Ts in zip(with_r, Tss))
    np.testing.assert_allclose(without, 0.5 * np.array(Tss), rtol=0.1)
    explicit = ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=4.0)
    er = rc.simulate(DoubleIntegrator(), explicit, [1.0, 0.0], t_final=20.0, Ts=0.05, disturbance=DIST)
    se = np.abs(explicit.sigma(er.x[0, :, 0], er.x[0, :, 1])[er.t >= 10]).max()
    assert se > 4 * with_r[1]


@pytest.mark.parametrize("kw, field", [(dict(k1=0.0), "k1"), (dict(k2=-4.0), "k2"), (dict(lam=float("nan")), "lam"),
                                       (dict(b=0.0), "b")])
def test_implicit_sta_refuses_bad_parameters_by_name(kw, field):
    with pytest.raises(ParameterError, match=f"`{field}`"):
        ImplicitSuperTwisting(**kw)


# ------------------------------------------------------------------ implicit Levant differentiator
SIG = SumOfSines(amplitude=[[2.0]], omega=[[1.5]], phase=[[0.7]])   # q'' = 2 sin(1.5 t + 0.7): |q''| <= 2 <= L = 3


def differentiate(est, Ts, t_final=20.0, eps=0.0):
    """Errors (z0 - q, z1 - q') at the samples t >= 10 of ``est`` on the open-loop double integrator."""
    res = rc.simulate(DoubleIntegrator(), observed(est, ConstantControl()), [0.3, 1.0], t_final=t_final, Ts=Ts,
                      disturbance=SIG, sensor=rc.Sensor(noise_std=(eps, 0.0)) if eps else None, seed=1)
    x, z = res.x[0], res.z[0]
    if isinstance(est, ImplicitLevantDifferentiator):                  # z after tick k: the estimate at t_k
        e, t = z[:, :2] - x, res.t
    else:                                                              # explicit: z after tick k estimates t_(k+1)
        e, t = z[:-1, :2] - x[1:], res.t[1:]
    return np.abs(e[t >= 10]).max(axis=0)


def test_implicit_differentiator_step_is_the_backward_euler_formula():
    """One step from (z0, z1) with the new sample f: z0+ = f + e, z1+ = z1 - h lam0 L lambda, where (e, lambda) solve
    e = a - h lam1 L^(1/2) |e|^(1/2) sgn e - h^2 lam0 L lambda, a = z0 + h z1 - f; estimate = update; the first
    estimate is [y0, 0]."""
    est = ImplicitLevantDifferentiator(n=2, L=(3.0, 0.5), lam0=1.3, lam1=1.7)
    c = rec(est)
    zeta = np.zeros(est.nz)
    ImplicitLevantDifferentiator.start(0.0, np.array([0.4, -0.2]), c, zeta)
    yhat = np.zeros(4)
    ImplicitLevantDifferentiator.estimate(0.0, np.array([0.4, -0.2]), c, zeta, yhat)
    np.testing.assert_array_equal(yhat, [0.4, -0.2, 0.0, 0.0])
    rng = np.random.default_rng(9)
    h = 0.02
    for _ in range(40):
        z = np.r_[rng.normal(0, 1, 4), h]
        f = z[[0, 2]] + h * z[[1, 3]] + rng.normal(0, 1e-3, 2) * rng.choice([1e-2, 1, 1e2])
        zn = np.zeros(5)
        ImplicitLevantDifferentiator.update(0.0, 0.01, np.r_[f, 0.0, 0.0], np.zeros(2), c, z, zn)
        ImplicitLevantDifferentiator.estimate(0.0, np.r_[f, 0.0, 0.0], c, z, yhat)
        np.testing.assert_array_equal(yhat, zn[[0, 2, 1, 3]])
        assert zn[4] == 0.01
        for j, L in enumerate((3.0, 0.5)):
            k1, k2 = 1.7 * math.sqrt(L), 1.3 * L
            a = z[2 * j] + h * z[2 * j + 1] - f[j]
            e, lam = zn[2 * j] - f[j], (z[2 * j + 1] - zn[2 * j + 1]) / (h * k2)
            assert abs(e + h * k1 * sg(e, 0.5) + h * h * k2 * lam - a) <= 1e-12
            assert -1 - 1e-12 <= lam <= 1 + 1e-12 and (e == 0.0 or abs(lam - np.sign(e)) < 1e-12)


def test_implicit_differentiator_keeps_the_accuracy_without_the_explicit_chattering():
    """|q''| <= 2, L = 3, no noise: the implicit differentiator's z0 equals the sample (error 0 <= the O(Ts^2) bound)
    and its z1 error is at most sup|q''| Ts / 2 (0.0999, 0.05, 0.01 at Ts = 0.1, 0.05, 0.01: order 1); the explicit
    Levant differentiator (same L, lam) errs by 0.81, 0.40, 0.087 in z1 (8 times more) and 0.076 ... 9.7e-4 in z0."""
    Tss = (0.1, 0.05, 0.01)
    imp = np.array([differentiate(ImplicitLevantDifferentiator(L=3.0), Ts) for Ts in Tss])
    exp = np.array([differentiate(LevantDifferentiator(order=1, L=3.0), Ts) for Ts in Tss])
    assert np.all(imp[:, 0] <= 1e-12)
    assert np.all(imp[:, 1] <= 2.0 * np.array(Tss) / 2 * 1.001)
    assert abs(np.polyfit(np.log(Tss), np.log(imp[:, 1]), 1)[0] - 1.0) < 0.1
    assert np.all(exp[:, 1] > 5 * imp[:, 1]) and np.all(exp[:, 0] > 1e-4)


def test_implicit_differentiator_noise_accuracy_is_order_one_half():
    """Gaussian noise of std eps = 1e-4, 1e-3, 1e-2 (Ts = 1e-4): sup |z1 - q'| = 0.024, 0.064, 0.19, order 0.45 in eps
    (Levant's 1/2), and equal to the explicit differentiator's within 10 % at this small Ts."""
    eps = (1e-4, 1e-3, 1e-2)
    imp = np.array([differentiate(ImplicitLevantDifferentiator(L=3.0), 1e-4, eps=e)[1] for e in eps])
    p = np.polyfit(np.log(eps), np.log(imp), 1)[0]
    assert 0.4 <= p <= 0.6, p
    exp = differentiate(LevantDifferentiator(order=1, L=3.0), 1e-4, eps=1e-3)[1]
    assert abs(imp[1] / exp - 1) < 0.1


def test_implicit_differentiator_refuses_bad_parameters_by_name():
    for kw, field in [(dict(L=0.0), "L"), (dict(lam0=-1.0), "lam0"), (dict(lam1=float("nan")), "lam1"), (dict(n=0), "n")]:
        with pytest.raises(ParameterError, match=f"`{field}`"):
            ImplicitLevantDifferentiator(**kw)


# ------------------------------------------------------------------ the step API and generated C
LAWS = {"cta": (CTA, DIST, 1e-3), "gsta": (GeneralizedSuperTwisting(lam=2.0, k1=3.0, k2=4.0, mu1=1.3, mu2=0.7), DIST, 1e-3),
        "implicit": (ImplicitSuperTwisting(lam=2.0, k1=3.0, k2=4.0), DIST, 0.05)}


@pytest.mark.parametrize("which", sorted(LAWS))
def test_the_step_api_replays_the_engine(which):
    law, d, Ts = LAWS[which]
    res = rc.simulate(DoubleIntegrator(), law, [1.0, -0.5], t_final=1.0, Ts=Ts, disturbance=d)
    st = law.stepper(Ts)
    st.init(0.0, res.x[0, 0])
    for k in range(res.t.size - 1):
        np.testing.assert_array_equal(st.step(float(res.t[k]), np.ascontiguousarray(res.x[0, k])), res.u[0, k])


@gcc
@pytest.mark.parametrize("which", sorted(LAWS) + ["differentiator"])
def test_generated_c_replays_the_law(which, tmp_path):
    if which == "differentiator":
        from robustctl.controllers.twisting import Twisting
        law, d, Ts = observed(ImplicitLevantDifferentiator(L=3.0), Twisting(r1=3.0, r2=1.0)), DIST, 0.01
    else:
        law, d, Ts = LAWS[which]
    res = rc.simulate(DoubleIntegrator(), law, [1.0, -0.5], t_final=1.0, Ts=Ts, disturbance=d)
    assert replays_in_c(law, res, tmp_path, Ts, ny=2)
