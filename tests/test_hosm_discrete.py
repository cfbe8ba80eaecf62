"""Higher-order and discrete-time SMC: the published properties, measured.

Super-twisting gain conditions (Moreno-Osorio, Levant) and its finite-time bound; twisting;
fixed-time reaching (Polyakov); sliding accuracy O(Ts) for first order and O(Ts^2) for second
order (the order fitted over a decade of Ts); the Gao-Wang-Homaifa discrete reaching law; the
implicit (backward-Euler) sign reaching s = 0 exactly where the explicit one chatters."""
import math
import shutil

import numpy as np
import pytest

import robustctl as rc
from robustctl.analysis.accuracy_order import accuracy_order
from robustctl.analysis.sta_gain import _lmi, check_super_twisting, lyapunov_margin
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.controllers.discrete_smc import DiscreteSMC
from robustctl.controllers.twisting import Twisting, twisting_conditions
from robustctl.disturbances.sines import SumOfSines
from robustctl.errors import ParameterError
from robustctl.plants.double_integrator import DoubleIntegrator

#: a decade of sample periods (t_final = 4 s and 10 s are whole numbers of each)
TS_DECADE = [1e-4, 2e-4, 2.5e-4, 5e-4, 1e-3]
DIST = SumOfSines(amplitude=[[0.5]], omega=[[2.0]])          # d = 0.5 sin 2t: |d| <= 0.5, |d'| <= L = 1


# ------------------------------------------------------------------ super-twisting gain checker
@pytest.mark.parametrize("k1, k2", [(0.5, 0.3), (1.5, 1.1), (1.0, 3.0), (3.0, 2.0), (10.0, 5.0), (2.0, 0.9),
                                    (2.0, 1.2), (4.0, 1.05), (0.8, 6.0)])
def test_closed_form_condition_is_the_lmi(k1, k2):
    """Moreno-Osorio: the closed form says yes exactly where the convex search finds P > 0 with M(P) < 0."""
    L = 1.0
    c = check_super_twisting(k1, k2, L)
    assert c.lyapunov == (c.margin > 0)
    if c.lyapunov:
        assert c.P is not None
        P, M = _lmi([c.P[0, 0], c.P[0, 1], c.P[1, 1]], k1, k2, L)
        assert np.linalg.eigvalsh(P)[0] > 0 and np.linalg.eigvalsh(M)[-1] < 0
    else:
        # no P exists: the search's best is not feasible
        assert c.P is None
    if c.levant:
        assert c.lyapunov                      # Levant's condition implies the bounded-real one here


def test_margin_matches_the_frequency_response():
    """The closed form equals 1 - L max_w |1 / (k2 - 2 w^2 + j k1 w)| on a fine grid."""
    w = np.linspace(0, 20, 200001)
    for k1, k2 in [(1.0, 3.0), (3.0, 2.0), (1.5, 1.1)]:
        g = np.max(1 / np.abs(k2 - 2 * w ** 2 + 1j * k1 * w))
        assert abs(lyapunov_margin(k1, k2, 1.0) - (1 - g)) < 1e-6


@pytest.mark.parametrize("k1, k2", [(3.0, 2.0), (6.0, 4.0)])
def test_super_twisting_converges_within_the_lyapunov_bound(k1, k2):
    """sigma' = STA + d, |d'| <= L = 1: (sigma, v + d) reach 0 (to 1e-4) before the bound 2 sqrt(lmax(P) V0) / q."""
    lam, e0, Ts = 2.0, 1.0, 1e-4
    c = check_super_twisting(k1, k2, 1.0)
    assert c.lyapunov
    law = ComposedSMC(lam=lam, reaching="super-twisting", k=k1, k2=k2)
    res = rc.simulate(DoubleIntegrator(), law, [e0, 0.0], t_final=10.0, Ts=Ts, disturbance=DIST)
    s = law.sigma(res.x[0, :, 0], res.x[0, :, 1])
    x2 = res.z[0, :, 1] + 0.5 * np.sin(2.0 * (res.t + Ts))       # v after the tick + d at the next sample
    T = c.convergence_time(lam * e0, 0.0)
    small = (np.abs(s) <= 1e-4) & (np.abs(x2) <= 1e-2)
    i = np.flatnonzero(small)
    assert i.size and res.t[i[0]] <= T, (res.t[i[0]] if i.size else None, T)
    assert np.all(np.abs(s[res.t >= T]) <= 1e-4)


def test_super_twisting_without_the_necessary_k2_fails_and_is_refused():
    """k2 < L: the checker refuses, and the loop indeed does not converge."""
    c = check_super_twisting(3.0, 0.5, 1.0)
    assert not c.lyapunov and not c.levant and c.convergence_time(1.0, 0.0) == np.inf
    law = ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=0.5)
    res = rc.simulate(DoubleIntegrator(), law, [1.0, 0.0], t_final=10.0, Ts=1e-4, disturbance=DIST)
    s = law.sigma(res.x[0, :, 0], res.x[0, :, 1])
    assert np.max(np.abs(s[res.t >= 8.0])) > 1e-2


# ------------------------------------------------------------------ sliding accuracy orders
def test_first_order_sign_accuracy_is_order_one():
    law = ComposedSMC(lam=2.0, k=3.0)
    a = accuracy_order(DoubleIntegrator(), law, [1.0, 0.0], lambda r: law.sigma(r.x[0, :, 0], r.x[0, :, 1]),
                       TS_DECADE, t_final=4.0, t_window=2.0, disturbance=DIST)
    assert 0.9 <= a.order <= 1.1, a.table()


def test_super_twisting_accuracy_is_order_two():
    law = ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=4.0)
    a = accuracy_order(DoubleIntegrator(), law, [1.0, 0.0], lambda r: law.sigma(r.x[0, :, 0], r.x[0, :, 1]),
                       TS_DECADE, t_final=4.0, t_window=2.0, disturbance=DIST)
    assert 1.8 <= a.order <= 2.2, a.table()


def test_twisting_accuracy_is_order_two_under_its_conditions():
    """Twisting on s = e, |d| <= C = 0.5 with r1 - r2 > C, r2 > C: finite-time, |e| = O(Ts^2)."""
    assert twisting_conditions(3.0, 1.0, 0.5)
    law = Twisting(r1=3.0, r2=1.0)
    a = accuracy_order(DoubleIntegrator(), law, [1.0, 0.0], lambda r: r.x[0, :, 0], TS_DECADE,
                       t_final=10.0, t_window=8.0, disturbance=DIST)
    assert 1.8 <= a.order <= 2.2, a.table()


def test_twisting_refuses_r1_below_r2():
    with pytest.raises(ParameterError, match="`r1`"):
        Twisting(r1=1.0, r2=2.0)


# ------------------------------------------------------------------ fixed-time reaching (Polyakov 2012)
def test_fixed_time_reaching_bound_holds_for_any_initial_sigma():
    """sigma' = -(k |s|^a + kq |s|^p) sgn s reaches 0 before 1/(k(1-a)) + 1/(kq(p-1)) from s0 = 2 ... 2e4."""
    k, a, kq, p, lam, Ts = 2.0, 0.5, 2.0, 2.0, 2.0, 1e-5
    T_max = 1 / (k * (1 - a)) + 1 / (kq * (p - 1))
    law = ComposedSMC(lam=lam, reaching="fixed-time", k=k, alpha=a, kq=kq, pf=p)
    x0 = [[e0, 0.0] for e0 in (1.0, 100.0, 1e4)]
    res = rc.simulate(DoubleIntegrator(), law, x0, t_final=1.5, Ts=Ts, record_every=10)
    times = []
    for i in range(3):
        s = law.sigma(res.x[i, :, 0], res.x[i, :, 1])
        times.append(res.t[np.flatnonzero(np.abs(s) <= 1e-3)[0]])
    assert max(times) <= T_max, (times, T_max)
    assert times[2] < 1.1 * times[1]          # 100 times further away, about the same time: fixed, not finite


# ------------------------------------------------------------------ discrete-time laws
def surface(law, res):
    return law.sigma(res.x[0, :, 0], res.x[0, :, 1])


def test_gao_reaching_law_recursion_and_band():
    """s_{k+1} = (1 - q Ts) s_k - eps Ts sgn s_k at every sample; after crossing |s| <= eps Ts; the 2-cycle
    amplitude is eps Ts / (2 - q Ts) (Gao, Wang & Homaifa 1995). Plant input gain and damping known."""
    Ts, q, eps = 1e-2, 5.0, 1.0
    law = DiscreteSMC(reaching="gao", lam=2.0, k=eps, kq=q, a_v=-0.5, b=2.0)
    res = rc.simulate(DoubleIntegrator(b=2.0, c=0.5), law, [1.0, 0.0], t_final=6.0, Ts=Ts)
    s = surface(law, res)
    want = (1 - q * Ts) * s[:-1] - eps * Ts * np.sign(s[:-1])
    np.testing.assert_allclose(s[1:], want, rtol=0, atol=1e-10)           # RK4 error of the damped plant
    cross = np.flatnonzero(np.sign(s[1:]) != np.sign(s[:-1]))[0] + 1
    assert np.all(np.abs(s[cross:]) <= eps * Ts + 1e-10)
    np.testing.assert_allclose(np.abs(s[-20:]), eps * Ts / (2 - q * Ts), rtol=1e-8)     # deviation decays as (1 - q Ts)^k


def test_implicit_sign_reaches_zero_exactly_where_the_explicit_one_chatters():
    """Acary-Brogliato: backward-Euler sign reaches s = 0 to rounding in ceil(s0 / (k Ts)) steps and the command
    then varies smoothly; the explicit sign switches every sample with |s| up to k Ts."""
    Ts, k, lam = 1e-2, 1.0, 2.0
    s0 = lam * 1.0
    out = {}
    for kind in ("implicit", "explicit"):
        law = DiscreteSMC(reaching=kind, lam=lam, k=k)
        res = rc.simulate(DoubleIntegrator(), law, [1.0, 0.0], t_final=4.0, Ts=Ts)
        out[kind] = (surface(law, res), res.u[0, :-1, 0])
    s, u = out["implicit"]
    n_reach = math.ceil(s0 / (k * Ts))
    assert np.all(np.abs(s[n_reach:]) <= 1e-14 * s0)
    assert np.all(np.abs(s[:n_reach]) > 1e-3)
    du = np.diff(u[n_reach + 1:])
    assert np.all(np.sign(du) == np.sign(du[0]))                          # no switching: monotone
    assert np.all(np.abs(du) <= 1.01 * lam * Ts * np.abs(u[n_reach + 1:-1]))   # u' = -lam u on s = 0
    s, u = out["explicit"]
    late = slice(n_reach + 10, None)
    assert np.max(np.abs(s[late])) >= 0.99 * k * Ts                       # chatters at k Ts
    du = np.diff(u[late])
    assert np.all(np.sign(du[1:]) == -np.sign(du[:-1]))                   # switches every sample


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
@pytest.mark.parametrize("law", [DiscreteSMC(reaching="gao", lam=2.0, k=1.0, kq=5.0, a_v=-0.5, b=2.0),
                                 Twisting(r1=3.0, r2=1.0)], ids=["discrete", "twisting"])
def test_generated_c_replays_the_law(law, tmp_path):
    from robustctl.codegen.harness import build, replay
    res = rc.simulate(DoubleIntegrator(b=2.0, c=0.5), law, [1.0, 0.0], t_final=2.0, Ts=1e-2)
    n = res.t.size - 1
    U = replay(build(law, tmp_path, Ts=1e-2, nr=0), res.x[0, :n], np.zeros((n, 0)))
    assert np.max(np.abs(U - res.u[0, :n])) <= 1e-12 * np.max(np.abs(res.u[0, :n]))
