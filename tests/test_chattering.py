"""Issue 33, part 7: chattering with the actuator in the loop (analysis/limit_cycle.py). The describing functions
against their Fourier integrals, Boiko's LPRS against its closed form and an event-driven solution of the relay
loop, and every prediction (relay, boundary layer, super-twisting behind first- and second-order actuators)
against the engine's simulation."""
import math

import control
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

import robustctl as rc
from robustctl.analysis.limit_cycle import (SQRT_DF, Loop, first_order_actuator, lprs, measure_cycle, relay_df,
                                            relay_df_gain, relay_lprs, sampling_delay, saturation_df,
                                            saturation_df_gain, second_order_actuator, super_twisting_df,
                                            super_twisting_df_gain)
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.errors import ParameterError
from robustctl.plants.statespace import StateSpace


def _first_harmonic(f, a):
    """b1 / a of f(a sin t): (1 / (pi a)) int_0^2pi f(a sin t) sin t dt."""
    return quad(lambda t: f(a * math.sin(t)) * math.sin(t), 0.0, 2 * math.pi, limit=200)[0] / (math.pi * a)


def test_describing_functions_are_the_first_fourier_coefficients():
    for a in (0.013, 0.37, 2.9):
        assert SQRT_DF * a ** -0.5 == pytest.approx(_first_harmonic(lambda x: math.copysign(abs(x) ** 0.5, x), a),
                                                    rel=1e-9)
        assert relay_df_gain(a, 1.7) == pytest.approx(_first_harmonic(lambda x: 1.7 * np.sign(x), a), rel=1e-9)
        for phi in (0.05, 0.5, 5.0):
            assert saturation_df_gain(a, 1.7, phi) == pytest.approx(
                _first_harmonic(lambda x: 1.7 * min(1.0, max(-1.0, x / phi)), a), rel=1e-8)
    assert SQRT_DF == pytest.approx(1.11284, abs=1e-5)
    # super-twisting: k1 |s|^(1/2) sgn s + k2 int sgn(s) dt; the zero-mean integral of sgn(sin w t) is the triangle
    # (pi/2 - |w t mod 2 pi - pi|) / w, first harmonic -(4 / (pi w)) cos w t: -j 4 k2 / (pi a w)
    a, w, k1, k2 = 0.21, 37.0, 2.3, 5.1
    tri = lambda t: (math.pi / 2 - abs((w * t) % (2 * math.pi) - math.pi)) / w     # noqa: E731  int sgn(sin w t) dt
    T = 2 * math.pi / w
    u = lambda t: k1 * math.copysign(abs(a * math.sin(w * t)) ** 0.5, math.sin(w * t)) + k2 * tri(t)   # noqa: E731
    b1 = 2 / T * quad(lambda t: u(t) * math.sin(w * t), 0, T, limit=200)[0]
    a1 = 2 / T * quad(lambda t: u(t) * math.cos(w * t), 0, T, limit=200)[0]
    assert complex(super_twisting_df_gain(a, w, k1, k2)) == pytest.approx((b1 + 1j * a1) / a, rel=1e-8)


def test_lprs_of_an_integrator_behind_a_lag_is_boikos_closed_form():
    K, T = 2.5, 0.013
    loop = Loop(([K], [1.0, 0.0]), first_order_actuator(T))
    w = np.array([20.0, 150.0, 900.0, 4000.0])
    al = np.pi / (w * T)
    want = -0.5 * K * T * (1 - al / np.sinh(al)) - 1j * np.pi ** 2 * K / (8 * w) * (1 - 2 / al * np.tanh(al / 2))
    J = lprs(loop, w)
    assert np.allclose(J.real, want.real, rtol=1e-6) and np.allclose(J.imag, want.imag, rtol=2e-4)
    assert np.all(J.imag < 0)                                      # no root: the lagged relay slides, no cycle
    assert not relay_lprs(loop, 1.0).exists and not relay_df(loop, 1.0).exists


def test_relay_on_an_integrator_with_delay_is_the_triangle_wave():
    """sigma' = b u, u = -k sgn(sigma(t - theta)): period 4 theta, amplitude b k theta (LPRS, exact); the DF
    has the frequency right and the amplitude 8 / pi^2 of it."""
    b, k, theta = 2.5, 1.7, 3e-3
    loop = Loop(([b], [1.0, 0.0]), delay=theta)
    exact, df = relay_lprs(loop, k), relay_df(loop, k)
    assert exact.frequency == pytest.approx(np.pi / (2 * theta), rel=1e-9)
    assert exact.amplitude == pytest.approx(b * k * theta, rel=1e-3)
    assert df.frequency == pytest.approx(np.pi / (2 * theta), rel=1e-9)
    assert df.amplitude == pytest.approx(8 * b * k * theta / np.pi ** 2, rel=1e-9)
    assert sampling_delay(2 * theta) == theta


def _relay_loop(g, tau, theta, k, bias, t_final):
    """Event-driven solution of sigma' = g v, v' = (u + bias - v) / tau, u = -k sgn(sigma(t - theta)): integrate to
    the next zero of sigma or the next delayed switch, whichever comes first."""
    def f(t, y, u):
        return [g * y[1], (u + bias - y[1]) / tau]

    def cross(t, y, u):
        return y[0]
    cross.terminal = True
    y, t, u, pending, ts, ss = np.array([1e-3, 0.0]), 0.0, -k, [], [], []
    while t < t_final:
        t_end = pending[0][0] if pending else t_final
        sol = solve_ivp(f, (t, t_end), y, args=(u,), events=cross, rtol=1e-11, atol=1e-14, max_step=tau / 20)
        ts.append(sol.t)
        ss.append(sol.y[0])
        y, t = sol.y[:, -1].copy(), sol.t[-1]
        if sol.status == 1:                                   # sigma = 0: the relay turns theta later
            y[0] = math.copysign(1e-300, y[1])                # just past the zero, so it is not found again
            pending.append((t + theta, -k * math.copysign(1.0, y[1])))
        elif pending and t >= pending[0][0]:
            u = pending.pop(0)[1]
    return np.concatenate(ts), np.concatenate(ss)


@pytest.mark.parametrize("bias", [0.0, 0.45])
def test_relay_lprs_is_the_exact_cycle_behind_a_lag_and_a_delay(bias):
    """Integrator (g = 3) behind a 4 ms lag and a 0.6 ms delay, relay k = 1.3: LPRS's frequency and extremes of
    sigma against the event-driven solution of the loop (to 0.3 %); with a bias the cycle is asymmetric."""
    g, tau, theta, k = 3.0, 4e-3, 6e-4, 1.3
    loop = Loop(([g], [1.0, 0.0]), first_order_actuator(tau), delay=theta)
    c = relay_lprs(loop, k, bias=bias)
    t, s = _relay_loop(g, tau, theta, k, bias, 0.25)
    m = measure_cycle(t, s, t_start=0.15)
    assert c.frequency == pytest.approx(m.frequency, rel=3e-3)
    assert c.sigma_max == pytest.approx(m.sigma_max, rel=3e-3) and c.sigma_min == pytest.approx(m.sigma_min, rel=3e-3)
    if bias:
        assert c.sigma_max > 1.3 * -c.sigma_min                       # the bias drives sigma up between switches
    else:
        assert c.sigma_max == pytest.approx(-c.sigma_min, rel=1e-6)
        assert relay_df(loop, k).amplitude == pytest.approx(m.amplitude, rel=0.25)


# -- against the engine: a double integrator x2' = b v behind the actuator, sigma = lam x1 + x2 ---------------------
B, LAM, TS, K1, K2 = 2.0, 1.0, 1e-4, 3.0, 4.0


def _plant(actuator):
    """[x1, x2, actuator states (2)] with y = [x1, x2]; a first-order actuator carries an unused decaying state, so
    both actuators share one state size (one kernel)."""
    kind, p = actuator
    if kind == "lag":
        A = ((0, 1, 0, 0), (0, 0, B, 0), (0, 0, -1 / p[0], 0), (0, 0, 0, -1.0))
        Bu = ((0,), (0,), (1 / p[0],), (0,))
    else:
        wn, z = p
        A = ((0, 1, 0, 0), (0, 0, B, 0), (0, 0, 0, 1), (0, 0, -wn ** 2, -2 * z * wn))
        Bu = ((0,), (0,), (0,), (wn ** 2,))
    return StateSpace(A=A, B=Bu, C=((1, 0, 0, 0), (0, 1, 0, 0)), D=((0,), (0,)))


def _loop(actuator):
    """The exact loop from the commanded sigma-dot w to sigma: the law's u = -lam x2 + w (its equivalent part)
    closes an inner loop, sigma = b (s + lam) A / (s (s + lam b A)) w; sampled: delay Ts / 2."""
    kind, p = actuator
    act = first_order_actuator(*p) if kind == "lag" else second_order_actuator(*p)
    s = control.tf("s")
    return Loop(B * (s + LAM) * act / (s * (s + LAM * B * act)), delay=sampling_delay(TS))


ACTS = [("lag", (5e-3,)), ("lag", (20e-3,)), ("second", (100.0, 0.5)), ("second", (300.0, 0.3))]
PHI = {("lag", (5e-3,)): (2e-4, 5e-4), ("lag", (20e-3,)): (2e-4, 5e-4),                  # (cycle, none)
       ("second", (100.0, 0.5)): (0.04, 0.1), ("second", (300.0, 0.3)): (0.02, 0.05)}


@pytest.fixture(scope="module")
def runs():
    cases = []
    for act in ACTS:
        cases += [(act, "relay", ComposedSMC(lam=LAM, reaching="constant", k=K1)),
                  (act, "sat", ComposedSMC(lam=LAM, reaching="saturation", k=K1, phi=PHI[act][0])),
                  (act, "sat-none", ComposedSMC(lam=LAM, reaching="saturation", k=K1, phi=PHI[act][1])),
                  (act, "sta", ComposedSMC(lam=LAM, reaching="super-twisting", k=K1, k2=K2))]
    x0 = np.zeros((len(cases), 4))
    x0[:, 0] = 0.01
    res = rc.simulate([_plant(a) for a, _, _ in cases], [law for _, _, law in cases], x0, t_final=2.0, Ts=TS)
    assert res.ok.all()
    out = {}
    for i, (act, name, _) in enumerate(cases):
        out[act, name] = measure_cycle(res.t, LAM * res.x[i, :, 0] + res.x[i, :, 1], t_start=1.5)
    return out


@pytest.mark.parametrize("act", ACTS, ids=lambda a: f"{a[0]}{a[1]}")
def test_relay_cycle_against_the_engine(runs, act):
    """LPRS (the sampling as a delay Ts / 2): amplitude within 6 %, frequency within 2 % behind a lag; within 1 %
    behind a second-order actuator. The DF: 15 % and 10 % behind a lag (it leaves out the harmonics), 2 % behind the
    second-order actuator (the loop filters them)."""
    m, loop = runs[act, "relay"], _loop(act)
    lp, df = relay_lprs(loop, K1), relay_df(loop, K1)
    tol_a, tol_w, df_a, df_w = (0.06, 0.02, 0.15, 0.10) if act[0] == "lag" else (0.01, 0.01, 0.02, 0.01)
    assert lp.amplitude == pytest.approx(m.amplitude, rel=tol_a) and lp.frequency == pytest.approx(m.frequency,
                                                                                                   rel=tol_w)
    assert df.amplitude == pytest.approx(m.amplitude, rel=df_a) and df.frequency == pytest.approx(m.frequency,
                                                                                                  rel=df_w)


@pytest.mark.parametrize("act", ACTS, ids=lambda a: f"{a[0]}{a[1]}")
def test_boundary_layer_and_super_twisting_cycles_against_the_engine(runs, act):
    """The boundary layer: a cycle where k abs(W) / phi > 1 at the phase crossover (DF amplitude within 8 %), none
    where it is below 1 (the simulated sigma settles: its amplitude below 1e-3 of the relay's). Super-twisting
    (DF): amplitude within 3 %, frequency within 2 %."""
    loop = _loop(act)
    sat, none = saturation_df(loop, K1, PHI[act][0]), saturation_df(loop, K1, PHI[act][1])
    m = runs[act, "sat"]
    assert sat.exists and sat.amplitude == pytest.approx(m.amplitude, rel=0.08)
    assert sat.frequency == pytest.approx(m.frequency, rel=0.1)
    assert not none.exists and runs[act, "sat-none"].amplitude < 1e-3 * runs[act, "relay"].amplitude
    sta, m = super_twisting_df(loop, K1, K2), runs[act, "sta"]
    assert sta.amplitude == pytest.approx(m.amplitude, rel=0.03) and sta.frequency == pytest.approx(m.frequency,
                                                                                                    rel=0.02)


def test_super_twisting_amplitude_grows_as_the_square_of_the_lag():
    """Behind 1 / (tau s + 1) on b / s without delay, a = (4 k2 tau / (pi SQRT_DF k1))^2 whatever b."""
    for tau, b in ((2e-3, 0.7), (8e-3, 4.0)):
        c = super_twisting_df(Loop(([b], [1.0, 0.0]), first_order_actuator(tau)), 2.2, 3.1)
        assert c.amplitude == pytest.approx((4 * 3.1 * tau / (np.pi * SQRT_DF * 2.2)) ** 2, rel=1e-9)


def test_bad_inputs_are_refused_with_the_field_and_the_fix():
    with pytest.raises(ParameterError, match="`plant`.*not a transfer function"):
        Loop("1/s")
    with pytest.raises(ParameterError, match="`plant`.*improper"):
        Loop(([1.0, 0.0, 1.0], [1.0, 1.0]))
    with pytest.raises(ParameterError, match="`delay`"):
        Loop(([1.0], [1.0, 0.0]), delay=-1e-3)
    with pytest.raises(ParameterError, match="`tau`"):
        first_order_actuator(0.0)
    with pytest.raises(ParameterError, match="`zeta`"):
        second_order_actuator(100.0, -0.1)
    loop = Loop(([1.0], [1.0, 0.0]), first_order_actuator(0.01), delay=1e-4)
    with pytest.raises(ParameterError, match="`bias`.*raise k"):
        relay_lprs(loop, 1.0, bias=1.0)
    with pytest.raises(ParameterError, match="`loop`.*integrators"):
        relay_lprs(Loop(([1.0], [1.0, 1.0]), delay=1e-3), 1.0, bias=0.2)
    with pytest.raises(ParameterError, match="`k`"):
        relay_df(loop, 0.0)
    with pytest.raises(ParameterError, match="`loop`.*Loop"):
        super_twisting_df(([1.0], [1.0, 0.0]), 1.0, 1.0)


def test_decide_settles_the_may_skip_cases_of_a_lagged_scalar_srsmc():
    """SR-SMC on x' = g u behind a 10 ms lag (g = 2, M0 = 1, lambda = 0.1, Ts = 1 ms): at eps = 5 mm and 1 mm the
    sampling check says "may skip" (ratio 1.8 and 9.0, recapture 0.03 and 0.13). The steady cycle's excursion
    (chattering_ratio 0.30 and 1.48) decides: at 5 mm sigma_tilde stays on its manifold and x settles; at 1 mm it
    is thrown off, sigma_tilde drifts over the manifolds at lambda and x stays where it started."""
    from robustctl.analysis.srsmc_condition import recapture_check, sampling_check
    from robustctl.analysis.srsmc_lag import chattering_ratio, channel_verdicts, decide
    from robustctl.controllers.srsmc import SelfReconfiguringSMC
    from robustctl.plants.lagged import lagged
    from robustctl.plants.switching_direction import SwitchingDirection
    g, M0, Ts, tau, lam, epss = 2.0, 1.0, 1e-3, 10e-3, 0.1, (0.005, 0.001)
    plant = lagged(SwitchingDirection(f1=0.0, a=0.0, b0=g), tau=tau)
    res = rc.simulate([plant] * 2, [SelfReconfiguringSMC(M0=(M0,), lam=(lam,), eps=(e,)) for e in epss],
                      np.tile(plant.lagged_x0([1.0], 0.0), (2, 1)), t_final=25.0, Ts=Ts)
    late = np.abs(res.x[:, res.t >= 20.0, 0]).max(axis=1)
    got = []
    for e in epss:
        ch = channel_verdicts(sampling_check([g], [M0], Ts, [e], tau=tau, drift=lam, warn=False),
                              recapture_check([g], [M0], Ts, [e], tau=tau, drift=lam))
        assert ch == ["may skip"]
        chatter = chattering_ratio([g], [g], [M0], Ts, tau, [e], [lam])
        got.append(decide(ch, chatter)[0])
        # the excursion is the exact relay cycle: the same loop as relay_lprs, scaled by eps
        c = relay_lprs(Loop(([g], [1.0, 0.0]), first_order_actuator(tau), Ts / 2), M0, bias=lam / g)
        assert chatter[0] == pytest.approx(c.excursion / e, rel=1e-12)
    assert got == ["slides", "skips"]
    assert late[0] < 0.01 and late[1] > 0.99, late
    assert np.isnan(chattering_ratio([g], [g], [M0], Ts, tau, [0.005], [lam], rate=50.0)[0])    # rate limit: n/a
    assert chattering_ratio([g], [g], [M0], Ts, tau, [0.005], [2.5])[0] == math.inf             # (6.23) fails
    assert decide(["slides", "skips", "may skip"], [5.0, 0.1, math.nan]) == ["slides", "skips", "may skip"]


def test_series_lengths_are_checked():
    loop = Loop(([1.0], [1.0, 0.0]), first_order_actuator(0.01), delay=1e-4)
    with pytest.raises(ParameterError, match="`n_terms`.*>= 2"):
        lprs(loop, 100.0, n_terms=1)
    with pytest.raises(ParameterError, match="`n_harmonics`"):
        relay_lprs(loop, 1.0, n_harmonics=2.5)
    with pytest.raises(ParameterError, match="`omega`.*positive"):
        lprs(loop, [100.0, -1.0])
    with pytest.raises(ParameterError, match="`sigma`.*does not match"):
        measure_cycle([0.0, 1.0, 2.0], [0.0, 1.0])
