"""Estimators on the measurement side: Levant's differentiator (its accuracy orders in the noise level
and in Ts), the high-gain observer (error orders in eps), the extended-state observer (error ~ 3 w / w0),
the disturbance observer (its exact first-order recursion), and their composition with a law
(``observed``) in the engine, the step API and generated C."""
import pickle
import shutil

import numpy as np
import pytest

import robustctl as rc
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.controllers.constant import ConstantControl
from robustctl.controllers.observed import observed
from robustctl.disturbances.sines import SumOfSines
from robustctl.errors import ParameterError
from robustctl.estimators.dob import DisturbanceObserver
from robustctl.estimators.eso import ExtendedStateObserver
from robustctl.estimators.high_gain import HighGainObserver
from robustctl.estimators.levant import LevantDifferentiator
from robustctl.plants.double_integrator import DoubleIntegrator
from robustctl.plants.linear import LinearPlant

#: q = sin t (every derivative bounded by 1), u has no effect
OSC = LinearPlant(A=[[0, 1], [-1, 0]], B=[[0], [0]])
OPEN = ConstantControl(value=(0.0,))
DIST = SumOfSines(amplitude=[[0.5]], omega=[[2.0]])


def slope(x, y):
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def oscillator_errors(est, Ts, sigma=0.0, t_final=10.0, t_late=5.0):
    """sup over t >= t_late of |state_i - f^(i)| for the estimator state after each tick (an estimate at t + Ts)."""
    res = rc.simulate(OSC, observed(est, OPEN), [0.0, 1.0], t_final=t_final, Ts=Ts,
                      sensor=rc.Sensor(noise_std=(sigma, 0.0)), seed=1)
    t1 = res.t + Ts
    derivs = [np.sin(t1), np.cos(t1), -np.sin(t1), -np.cos(t1)]
    late = res.t >= t_late
    return res, derivs, late


def levant_errors(m, Ts, sigma):
    res, f, late = oscillator_errors(LevantDifferentiator(order=m, L=1.0), Ts, sigma)
    return [np.max(np.abs(res.z[0, late, i] - f[i][late])) for i in range(m + 1)]


@pytest.mark.parametrize("m", [1, 2])
def test_levant_accuracy_orders_in_ts(m):
    """No noise: |z_i - f^(i)| = O(Ts^(m+1-i)) (Levant 2003; Livne & Levant 2014), fitted over a decade, +-0.15."""
    Ts = [1e-4, 2e-4, 5e-4, 1e-3]
    E = np.array([levant_errors(m, h, 0.0) for h in Ts])
    for i in range(m + 1):
        assert abs(slope(Ts, E[:, i]) - (m + 1 - i)) <= 0.15, (i, E[:, i])


@pytest.mark.parametrize("m", [1, 2])
def test_levant_accuracy_orders_in_the_noise(m):
    """Noise of size eps (Gaussian, std 1e-7 ... 1e-4; Ts = 1e-4): |z_i - f^(i)| = O(eps^((m+1-i)/(m+1))), +-0.15."""
    S = [1e-7, 1e-6, 1e-5, 1e-4]
    E = np.array([levant_errors(m, 1e-4, s) for s in S])
    for i in range(m + 1):
        assert abs(slope(S, E[:, i]) - (m + 1 - i) / (m + 1)) <= 0.15, (i, E[:, i])


def test_high_gain_observer_error_orders_in_eps():
    """Model error |d| <= 1 (the observer assumes a double integrator, the plant oscillates): after the
    peaking, |q - x1^| = O(eps^2), |q' - x2^| = O(eps) (Khalil & Praly 2014)."""
    eps = [0.005, 0.01, 0.02, 0.04]
    e1, e2 = [], []
    for ep in eps:
        res, f, late = oscillator_errors(HighGainObserver(eps=ep), 1e-5, t_final=4.0, t_late=2.0)
        e1.append(np.max(np.abs(res.z[0, late, 0] - f[0][late])))
        e2.append(np.max(np.abs(res.z[0, late, 1] - f[1][late])))
    assert 1.85 <= slope(eps, e1) <= 2.15, e1
    assert 0.9 <= slope(eps, e2) <= 1.1, e2


def test_eso_total_disturbance_error_is_3w_over_w0():
    """The oscillator's total disturbance f = q'' = -sin t (w = 1): sup |z3 - f| ~ 3 w |f| / w0, order -1."""
    w0s = [20.0, 40.0, 80.0, 160.0]
    err = []
    for w0 in w0s:
        res, f, late = oscillator_errors(ExtendedStateObserver(w0=w0, reject=False), 1e-4)
        err.append(np.max(np.abs(res.z[0, late, 2] - f[2][late])))
    assert abs(slope(w0s, err) + 1.0) <= 0.1, err
    assert abs(err[-1] / (3.0 / w0s[-1]) - 1.0) <= 0.1, err


def test_disturbance_observer_follows_its_first_order_recursion():
    """Constant d: d^_{k+1} = (1 - l Ts) d^_k + l Ts d exactly (the sampled d^' = l (d - d^)), so d^ -> d."""
    d, l, Ts = 0.3, 20.0, 1e-3
    dob = DisturbanceObserver(l=l, reject=False)
    res = rc.simulate(DoubleIntegrator(), observed(dob, OPEN), [0.0, 0.0], t_final=1.0, Ts=Ts,
                      disturbance=SumOfSines(amplitude=[[0.0]], omega=[[1.0]], offset=[d]))
    # z after tick k holds p_{k+1}; with q'_{k+1} it gives d^_{k+1}
    dh = dob.d_hat(res.z[0, :-1], res.x[0, 1:])[:, 0]
    k = np.arange(1, res.t.size)
    np.testing.assert_allclose(dh, d * (1 - (1 - l * Ts) ** k), rtol=0, atol=1e-12)


# ------------------------------------------------------------------ composition with a law
LAW = ComposedSMC(lam=2.0, k=2.0, reaching="saturation", phi=0.05)


def test_law_on_estimates_ignores_the_velocity_measurement():
    """Levant and the high-gain observer read q only: velocity noise of std 100 changes nothing, bit for bit."""
    full = rc.simulate(DoubleIntegrator(), LAW, [1.0, 0.0], t_final=8.0, Ts=1e-3, disturbance=DIST)
    e_full = np.max(np.abs(full.x[0, full.t >= 5.0, 0]))
    for est in (LevantDifferentiator(order=2, L=50.0), HighGainObserver(eps=0.01)):
        ctl = observed(est, LAW)
        a = rc.simulate(DoubleIntegrator(), ctl, [1.0, 0.0], t_final=8.0, Ts=1e-3, disturbance=DIST)
        b = rc.simulate(DoubleIntegrator(), ctl, [1.0, 0.0], t_final=8.0, Ts=1e-3, disturbance=DIST,
                        sensor=rc.Sensor(noise_std=(0.0, 100.0)), seed=4)
        assert (a.status == 0).all()
        np.testing.assert_array_equal(a.x, b.x)
        assert np.max(np.abs(a.x[0, a.t >= 5.0, 0])) < 2.5 * e_full      # close to the law on the true state


@pytest.mark.parametrize("est", [ExtendedStateObserver(w0=50.0), DisturbanceObserver(l=20.0)], ids=["eso", "dob"])
def test_disturbance_rejection_shrinks_the_boundary_layer_error(est):
    """The saturation law alone keeps |e| ~ phi |d| / (lam k); with the disturbance estimate subtracted, < half."""
    alone = rc.simulate(DoubleIntegrator(), LAW, [1.0, 0.0], t_final=8.0, Ts=1e-3, disturbance=DIST)
    comp = rc.simulate(DoubleIntegrator(), observed(est, LAW), [1.0, 0.0], t_final=8.0, Ts=1e-3, disturbance=DIST)
    late = alone.t >= 5.0
    assert np.max(np.abs(comp.x[0, late, 0])) < 0.5 * np.max(np.abs(alone.x[0, late, 0]))


def test_observed_law_through_the_step_api_and_pickle():
    ctl = observed(ExtendedStateObserver(w0=50.0), ComposedSMC(lam=2.0, k=1.0, reaching="super-twisting", k2=2.0))
    res = rc.simulate(DoubleIntegrator(), ctl, [1.0, 0.0], t_final=1.0, Ts=1e-3, disturbance=DIST)
    assert res.controller_state_names == ("z1_0", "z2_0", "f_hat0", "ie0", "v0")
    st = ctl.stepper(1e-3)
    st.init(0.0, res.x[0, 0])
    for k in range(res.t.size - 1):
        np.testing.assert_array_equal(st.step(float(res.t[k]), np.ascontiguousarray(res.x[0, k])), res.u[0, k])
    back = pickle.loads(pickle.dumps(ctl))
    assert back == ctl and type(back) is type(ctl)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
@pytest.mark.parametrize("est", [ExtendedStateObserver(w0=50.0), LevantDifferentiator(order=2, L=50.0),
                                 DisturbanceObserver(l=20.0)], ids=["eso", "levant", "dob"])
def test_generated_c_replays_an_observed_law(est, tmp_path):
    from robustctl.codegen.harness import build, replay
    ctl = observed(est, ComposedSMC(lam=2.0, k=1.0, reaching="super-twisting", k2=2.0))
    res = rc.simulate(DoubleIntegrator(), ctl, [1.0, 0.0], t_final=2.0, Ts=1e-3, disturbance=DIST)
    n = res.t.size - 1
    U = replay(build(ctl, tmp_path, Ts=1e-3, ny=2, nr=0), res.x[0, :n], np.zeros((n, 0)))
    assert np.max(np.abs(U - res.u[0, :n])) <= 1e-12 * np.max(np.abs(res.u[0, :n]))


def test_mismatched_channels_are_refused_by_name():
    with pytest.raises(ParameterError, match="`law`.*ny = 4.*estimates 2"):
        observed(LevantDifferentiator(n=1), ComposedSMC(n=2))
    with pytest.raises(ParameterError, match="`order`"):
        LevantDifferentiator(order=7)
