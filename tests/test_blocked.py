"""The blocked kernel (simulate(kernel="blocked")): vectorisable elementary functions, the lane
transform, sample independence and agreement with the scalar path."""
import math
import warnings
from dataclasses import dataclass

import numba
import numpy as np
import pytest

import robustctl as rc
from robustctl.errors import RobustCtlError
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.controllers.smc_quadrotor import SmcQuadrotor
from robustctl.controllers.state_feedback import StateFeedback
from robustctl.engine import lanes, vmath
from robustctl.engine.kernels import BlockedFallback
from robustctl.plants.quadrotor import Quadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory

X0_Q = [0, 0.1, 0.1, 0.1, 0, 0, 0, 0]
NOISE = rc.GaussianNoise(std=(1, .5, .5, .5))
KW = dict(t_final=1.0, Ts=1e-3, reference=quadrotor_trajectory(), noise=NOISE, record_every=50, seed=5)


@numba.njit(error_model="numpy")
def _apply(which, a, out):
    for i in range(a.shape[0]):
        x = a[i]
        if which == 0:
            out[i] = vmath.vcos_safe(x)
        elif which == 1:
            out[i] = vmath.vsin_safe(x)
        elif which == 2:
            out[i] = vmath.vlog(x)
        else:
            out[i] = vmath.vcos(x)


def _ulp_error(got, exact):
    exact64 = exact.astype(float)
    spacing = np.spacing(np.maximum(np.abs(exact64), np.finfo(float).tiny))
    return np.abs((got.astype(np.longdouble) - exact) / spacing.astype(np.longdouble)).astype(float)


def _arguments(lo_exp, hi_exp, n=200_000, seed=0):
    rng = np.random.default_rng(seed)
    mag = 10.0 ** rng.uniform(lo_exp, hi_exp, n)
    return mag * rng.choice([-1.0, 1.0], n)


def test_cos_sin_ulp_bound_over_the_whole_range():
    """<= 2 ulp (measured 1.71 cos, 1.64 sin) against the long-double C library, from 1e-300 to 1e300;
    the noise generator's sine-cosine pair too (1.41 measured, on its angles [0, 2 pi))."""
    for which, ref in ((0, np.cos), (1, np.sin)):
        a = np.concatenate([_arguments(-300, 0), _arguments(0, 6.2), _arguments(6.2, 300, 20_000),
                            np.arange(-2000, 2000) * (np.pi / 2)])          # near multiples of pi/2
        out = np.empty_like(a)
        _apply(which, a, out)
        exact = ref(a.astype(np.longdouble))
        assert np.max(_ulp_error(out, exact)) <= 2.0
    for special in (np.inf, -np.inf, np.nan):
        out = np.empty(1)
        _apply(0, np.array([special]), out)
        assert np.isnan(out[0])
    out = np.empty(1)
    _apply(1, np.array([-0.0]), out)
    assert out[0] == 0.0 and np.signbit(out[0])                       # sin(-0.0) = -0.0
    a = np.random.default_rng(2).uniform(0.0, 2 * np.pi, 200_000)
    s, c = np.empty_like(a), np.empty_like(a)
    _pair(a, s, c)
    assert np.max(_ulp_error(s, np.sin(a.astype(np.longdouble)))) <= 2.0
    assert np.max(_ulp_error(c, np.cos(a.astype(np.longdouble)))) <= 2.0


@numba.njit(error_model="numpy")
def _pair(a, s, c):
    for i in range(a.shape[0]):
        s[i], c[i] = vmath.vsincos(a[i])


def test_log_ulp_bound_over_the_whole_range():
    a = np.concatenate([10.0 ** np.random.default_rng(1).uniform(-323, 308, 400_000), [5e-324, 1.0, 2.0, 0.5]])
    out = np.empty_like(a)
    _apply(2, a, out)
    assert np.max(_ulp_error(out, np.log(a.astype(np.longdouble)))) <= 1.0
    out = np.empty(5)
    _apply(2, np.array([0.0, -1.0, np.inf, np.nan, -0.0]), out)
    assert out[0] == -np.inf and np.isnan(out[1]) and out[2] == np.inf and np.isnan(out[3]) and out[4] == -np.inf


def test_fast_cos_flags_an_argument_beyond_the_reduction_range():
    @numba.njit(error_model="numpy")
    def run(a, out):
        vmath.fp_flag_clear()
        for i in range(a.shape[0]):
            out[i] = vmath.vcos(a[i])
        return vmath.fp_flag_clear()

    out = np.empty(3)
    assert not run(np.array([0.0, 1.0, np.nextafter(vmath.REDUCTION_LIMIT, 0.0)]), out)
    assert run(np.array([0.0, 1e7, 1.0]), out) and np.isnan(out[1])


@numba.njit(error_model="numpy")
def _apply_small(which, a, out):
    vmath.fp_flag_clear()
    for i in range(a.shape[0]):
        out[i] = vmath.vcos_small(a[i]) if which == 0 else vmath.vsin_small(a[i])
    return vmath.fp_flag_clear()


@numba.njit(error_model="numpy")
def _apply_full(which, a, out):
    for i in range(a.shape[0]):
        out[i] = vmath.vcos(a[i]) if which == 0 else vmath.vsin(a[i])


def test_small_cos_sin_give_the_fast_bits_within_three_radians_and_flag_beyond():
    """vcos_small / vsin_small: bit for bit vcos / vsin for abs(x) <= 3 (random arguments, zeros, the
    smallest subnormals, and 20,000 ulp either side of the places where the reduction's quotient or the
    sine's branch changes: pi/4, pi/2, 1, 2, 3); beyond 3 nan and the overflow flag, up to 3 none."""
    rng = np.random.default_rng(11)
    parts = [rng.uniform(-3.0, 3.0, 2_000_000), rng.uniform(-1e-3, 1e-3, 200_000),
             10.0 ** rng.uniform(-320, 0, 100_000) * rng.choice([-1.0, 1.0], 100_000),
             np.array([0.0, -0.0, 5e-324, -5e-324, 3.0, -3.0, np.nextafter(3.0, 0.0)])]
    for p0 in (np.pi / 4, np.pi / 2, 1.0, 2.0, np.nextafter(3.0, 0.0)):
        v = p0 + np.arange(-20000, 1 if p0 > 2.9 else 20001) * np.spacing(p0)
        parts += [v, -v]
    a = np.concatenate(parts)
    assert np.abs(a).max() <= 3.0
    for which in (0, 1):
        small, full = np.empty_like(a), np.empty_like(a)
        assert not _apply_small(which, a, small)
        _apply_full(which, a, full)
        assert np.array_equal(small.view(np.int64), full.view(np.int64))
        out, ref = np.empty(3), np.empty(3)
        args = np.array([0.5, np.nextafter(3.0, 4.0) * (1 + 1e-15), 1.0])
        assert _apply_small(which, args, out)                        # just beyond 3: the flag
        _apply_full(which, args, ref)
        assert np.isnan(out[1]) and out[0] == ref[0] and out[2] == ref[2]
        assert _apply_small(which, np.array([-7.0]), out[:1]) and np.isnan(out[0])
        assert not _apply_small(which, np.array([np.inf, np.nan]), out[:2]) and np.isnan(out[:2]).all()


def test_blocked_matches_scalar_on_the_chapter4_loop():
    """Same statuses; states within 1e-9 relative: only cos/sin/log differ in the last bits."""
    plants = [Quadrotor(b=tuple(r)) for r in np.random.default_rng(3).uniform(0.3, 1.0, (70, 4))]
    for law in (RiseQuadrotor(), SmcQuadrotor(switching="sat")):
        a = rc.simulate(plants, law, X0_Q, kernel="scalar", **KW)
        b = rc.simulate(plants, law, X0_Q, kernel="blocked", **KW)
        assert (a.status == b.status).all()
        np.testing.assert_allclose(b.x, a.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.u_peak, a.u_peak, rtol=1e-9)


def test_sample_is_bit_identical_alone_in_a_block_and_in_a_batch():
    plants = [Quadrotor(b=tuple(r)) for r in np.random.default_rng(4).uniform(0.5, 1.0, (150, 4))]
    batch = rc.simulate(plants, RiseQuadrotor(), X0_Q, kernel="blocked", **KW)
    for i in (0, 31, 32, 63, 64, 149):
        alone = rc.simulate(plants[i], RiseQuadrotor(), X0_Q, kernel="blocked", seeds=[batch.seeds[i]],
                            **{k: v for k, v in KW.items() if k != "seed"})
        assert np.array_equal(alone.x[0], batch.x[i], equal_nan=True)
        assert np.array_equal(alone.u_peak[0], batch.u_peak[i])
    part = rc.simulate(plants[60:70], RiseQuadrotor(), X0_Q, kernel="blocked", seeds=batch.seeds[60:70],
                       **{k: v for k, v in KW.items() if k != "seed"})       # other block boundaries
    assert np.array_equal(part.x, batch.x[60:70], equal_nan=True)


def test_thread_count_does_not_change_a_sample():
    plants = [Quadrotor(b=tuple(r)) for r in np.random.default_rng(5).uniform(0.5, 1.0, (200, 4))]
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = rc.simulate(plants, RiseQuadrotor(), X0_Q, kernel="blocked", **KW)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = rc.simulate(plants, RiseQuadrotor(), X0_Q, kernel="blocked", **KW)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one.x, many.x, equal_nan=True)


def test_divergence_is_reported_per_sample():
    plants = [Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), Quadrotor(b=(0.8, 0.5, 0.7, 0.6))]
    ctrls = [RiseQuadrotor(), RiseQuadrotor(k1=(1e5, 6, 3, 3))]
    kw = dict(KW, divergence_limit=50.0)
    a = rc.simulate(plants, ctrls, X0_Q, kernel="scalar", **kw)
    b = rc.simulate(plants, ctrls, X0_Q, kernel="blocked", **kw)
    assert list(a.status) == list(b.status) and a.status[1] != 0 and a.status[0] == 0
    assert b.t_fail[1] == a.t_fail[1]
    assert np.isnan(b.x[1, -1]).all() and np.isfinite(b.x[0]).all()


def far_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = math.cos(p.w * x[0]) + u[0] + d[1]


@dataclass(frozen=True)
class FarCos(rc.Plant):
    """A plant whose cos argument leaves the arithmetic reduction range (|p.w x| ~ 1e7)."""

    w: float = 1e7
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(far_deriv)


def test_argument_beyond_the_reduction_range_reruns_with_the_safe_variant():
    law = StateFeedback(K=[[1.0, 2.0]])
    kw = dict(t_final=0.2, Ts=1e-3, seed=1)
    a = rc.simulate([FarCos()] * 3, law, [[1.0, 0.0], [0.5, 0], [0.0, 0.0]], kernel="scalar", **kw)
    b = rc.simulate([FarCos()] * 3, law, [[1.0, 0.0], [0.5, 0], [0.0, 0.0]], kernel="blocked", **kw)
    assert np.isfinite(b.x).all()               # the fast variant alone returns nan for such arguments
    # cos(1e7 x) amplifies last-bit differences of x by 1e7: compare the first periods only
    np.testing.assert_allclose(b.x[:, :5], a.x[:, :5], rtol=1e-6, atol=1e-12)


def loopy_step(t, Ts, y, r, c, z, u, znew):
    k = 0
    while k < 3:
        k += 1
    u[0] = -c.g * y[0] * k


@dataclass(frozen=True)
class Loopy(rc.Controller):
    g: float = 1.0
    nu, ny, nr = 1, 2, None
    step = staticmethod(loopy_step)


def test_a_construct_the_transform_cannot_handle_falls_back_to_scalar_once():
    from robustctl.plants.linear import LinearPlant
    p = LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]])
    kw = dict(t_final=0.05, Ts=1e-3)
    with pytest.warns(BlockedFallback, match="cannot be generated.*while loop"):
        got = rc.simulate(p, Loopy(), [1.0, 0.0], kernel="blocked", **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error", BlockedFallback)              # said once per combination
        again = rc.simulate(p, Loopy(), [1.0, 0.0], kernel="blocked", **kw)
    ref = rc.simulate(p, Loopy(), [1.0, 0.0], kernel="scalar", **kw)
    assert np.array_equal(got.x, ref.x) and np.array_equal(again.x, ref.x)


def test_unknown_kernel_is_refused_with_the_choices():
    from robustctl.errors import UnknownNameError
    with pytest.raises(UnknownNameError, match="blocked"):
        rc.simulate(Quadrotor(), RiseQuadrotor(), X0_Q, kernel="fast", **KW)


def test_layout_tables_follow_the_record():
    q = Quadrotor(b=(0.1, 0.2, 0.3, 0.4))
    lay = lanes.Layout(q.record_dtype())
    F, I = lay.tables(np.concatenate([q.pack(), Quadrotor().pack()]))
    leaf = lay.leaves[("b",)]
    assert F[leaf.offset:leaf.offset + 4, 0].tolist() == [0.1, 0.2, 0.3, 0.4]
    assert F[lay.leaves[("params", "m")].offset, 1] == Quadrotor().params.m


def test_blocked_matches_scalar_with_sensor_limits_rate_substeps_and_tableau():
    from robustctl.actuators import Limits
    from robustctl.plants.linear import LinearPlant
    from robustctl.sensor import Sensor
    p = LinearPlant(A=[[0, 1], [-2, -0.3]], B=[[0], [1]])
    x0 = np.random.default_rng(2).normal(size=(130, 2))
    kw = dict(t_final=2.0, Ts=1e-2, sensor=Sensor(noise_std=(0.01, 0.02), delay=2), limits=Limits(umin=-1.5, umax=1.5, rate=20.0),
              substeps=3, method="heun", noise=rc.GaussianNoise(std=(0.0, 0.3), every=2), seed=9, record_every=3)
    a = rc.simulate(p, StateFeedback(K=[[3.0, 1.0]]), x0, kernel="scalar", **kw)
    b = rc.simulate(p, StateFeedback(K=[[3.0, 1.0]]), x0, kernel="blocked", **kw)
    assert (a.status == b.status).all()
    np.testing.assert_allclose(b.x, a.x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.u, a.u, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.u_peak, a.u_peak, rtol=1e-9)


def _blocked_memo(sim, i, cls):
    """The key of the built blocked kernel whose component class i (0 plant, 1 controller) is ``cls``."""
    return [k for k, v in sim._BLOCKED.items() if isinstance(v, tuple) and k[i] is cls][0]


def _count_reruns(sim, memo, calls):
    """Wrap the safe kernel of a blocked combination (the numba build's builder, the C build's text):
    ``calls`` gets a 1 each time a rerun asks for it."""
    fast, make_safe, layouts, texts = sim._BLOCKED[memo]

    def counted(variant):
        if variant == "safe":
            calls.append(1)
        return texts(variant)
    sim._BLOCKED[memo] = (fast, lambda: calls.append(1) or make_safe(), layouts, counted)


@pytest.mark.parametrize("limit", [1e6, 1e100])
def test_a_diverging_sample_does_not_rerun_the_batch(limit):
    """A diverging lane is stopped at the divergence limit, long before anything in it overflows (the
    flag that triggers the safe rerun); its infinities and divisions by zero raise other flags."""
    import importlib
    sim = importlib.import_module("robustctl.engine.simulate")     # the module (the package exports the function)
    plants = [Quadrotor(b=(0.8, 0.5, 0.7, 0.6))] * 10
    ctrls = [RiseQuadrotor()] * 9 + [RiseQuadrotor(k1=(1e5, 6, 3, 3))]
    kw = dict(KW, noise=None, divergence_limit=limit)
    rc.simulate(plants, ctrls, X0_Q, kernel="blocked", **kw)
    memo = _blocked_memo(sim, 1, RiseQuadrotor)
    _count_reruns(sim, memo, calls := [])
    res = rc.simulate(plants, ctrls, X0_Q, kernel="blocked", **kw)
    assert res.status[9] != 0 and (res.status[:9] == 0).all()
    assert not calls


def test_odd_counts_of_noise_draw_the_scalar_kernels_numbers():
    """Three states measured with noise and three disturbance channels: the last number of each draw comes from
    the blocked generator's odd-count branch, from the scalar generator's key (vmath's log and sine-cosine
    differ from the C library's in the last bits only)."""
    from robustctl.plants.linear import LinearPlant
    p = LinearPlant(A=[[0, 1, 0], [0, 0, 1], [-1, -3, -3]], B=[[0], [0], [1]])
    law = StateFeedback(K=[[1.0, 2.0, 1.5]])
    x0 = np.array([[1.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.2, 0.0, -0.3]])
    kw = dict(t_final=0.5, Ts=1e-3, seed=3, noise=rc.GaussianNoise(std=0.3), sensor=rc.Sensor(noise_std=0.01))
    a = rc.simulate(p, law, x0, kernel="scalar", **kw)
    b = rc.simulate(p, law, x0, kernel="blocked", **kw)
    assert b.info["kernel"] == "blocked" and (a.status == 0).all() and (b.status == 0).all()
    np.testing.assert_allclose(b.x, a.x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.u, a.u, rtol=1e-9, atol=1e-12)
    quiet = rc.simulate(p, law, x0, kernel="blocked", **{**kw, "noise": None, "sensor": None})
    assert np.abs(quiet.x[:, :, 2] - b.x[:, :, 2]).max() > 1e-3      # the draws matter here


def blowup_deriv(t, x, u, d, p, dx):
    dx[0] = p.a * x[0] + u[0]
    dx[1] = (x[0] * 1e300) * 0.0          # 0 while |x[0]| < 1.8e8; beyond, overflow and then inf * 0: both flags


@dataclass(frozen=True)
class Blowup(rc.Plant):
    """x' = a x + u, and a second state that raises both flags once |x| passes 1.8e8."""

    a: float = 1000.0
    state_names = ("x", "b")
    input_names = ("u",)
    deriv = staticmethod(blowup_deriv)


def test_a_stopped_lane_is_zeroed_so_it_never_overflows():
    """x' = 1000 x - x: lane 0 passes the limit 1e6 at 14 ms. Left as it was, it would pass 1.8e8
    6 ms later and raise both flags (the safe rerun of its block); zeroed, it stays 0 and raises nothing."""
    import importlib
    sim = importlib.import_module("robustctl.engine.simulate")
    kw = dict(t_final=0.1, Ts=1e-3, record_every=10, divergence_limit=1e6, kernel="blocked")
    x0 = np.array([[1.0, 0.0], [0.0, 0.0], [0.5, 0.0]])
    law = StateFeedback(K=[[1.0, 0.0]])
    rc.simulate(Blowup(), law, x0, **kw)
    _count_reruns(sim, _blocked_memo(sim, 0, Blowup), calls := [])
    res = rc.simulate(Blowup(), law, x0, **kw)
    assert res.info["kernel"] == "blocked"
    assert list(res.status[:2]) == [rc.Status.DIVERGED, 0] and res.status[2] == rc.Status.DIVERGED
    # RK4 grows x by 2.7055 a period: past 1e6 at period 14 from 1, at period 15 from 0.5
    np.testing.assert_allclose(res.t_fail[[0, 2]], [0.014, 0.015], rtol=1e-12)
    assert not calls, "a stopped lane overflowed: its block ran again with the safe variant"


# -- which kernel runs: kernel="auto" (the default), the scalar kernel's serial and threaded entries --

def _sim_module():
    import importlib
    return importlib.import_module("robustctl.engine.simulate")


def test_auto_is_the_callers_choice_never_the_batch_size(monkeypatch):
    """300 samples (more than the 256 at which an earlier release switched kernels): the default runs the
    scalar kernel; within default_kernel("blocked") (what a study asks for) the blocked one; each gives
    sample 7 alone its bits in the batch."""
    from robustctl.engine.simulate import default_kernel
    plants = [Quadrotor(b=(0.5 + 0.001 * i, 0.5, 0.7, 0.6)) for i in range(300)]
    kw = dict(KW, t_final=0.1)
    scalar = rc.simulate(plants, RiseQuadrotor(), X0_Q, kernel="scalar", **kw)
    blocked = rc.simulate(plants, RiseQuadrotor(), X0_Q, kernel="blocked", **kw)
    assert not np.array_equal(scalar.x, blocked.x)               # the two differ in the last bits here
    auto = rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw)
    assert np.array_equal(auto.x, scalar.x) and auto.info["kernel"] == "scalar"
    with default_kernel("blocked"):
        study = rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw)
        alone = rc.simulate(plants[7], RiseQuadrotor(), X0_Q, **kw, seeds=[study.seeds[7]])
    assert np.array_equal(study.x, blocked.x) and study.info["kernel"] == "blocked"
    assert np.array_equal(alone.x[0], study.x[7])
    alone = rc.simulate(plants[7], RiseQuadrotor(), X0_Q, **kw, seeds=[auto.seeds[7]])
    assert np.array_equal(alone.x[0], auto.x[7])
    monkeypatch.setenv("ROBUSTCTL_KERNEL", "blocked")             # the process-wide switch
    assert np.array_equal(rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw).x, blocked.x)
    with pytest.raises(RobustCtlError, match="kernel"):
        with default_kernel("fast"):
            pass


def test_auto_falls_back_quietly_and_blocked_still_says_it(monkeypatch):
    from robustctl.engine.simulate import default_kernel
    from robustctl.plants.linear import LinearPlant
    p = LinearPlant(A=[[0, 1], [0, -1]], B=[[0], [1]])

    @dataclass(frozen=True)
    class Loopy2(Loopy):
        pass
    kw = dict(t_final=0.05, Ts=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", BlockedFallback)
        with default_kernel("blocked"):
            auto = rc.simulate(p, Loopy2(), [[1.0, 0.0], [0.5, 0.0]], **kw)
    with pytest.warns(BlockedFallback, match="while loop"):
        rc.simulate(p, Loopy2(), [[1.0, 0.0], [0.5, 0.0]], kernel="blocked", **kw)
    assert np.array_equal(auto.x, rc.simulate(p, Loopy2(), [[1.0, 0.0], [0.5, 0.0]], kernel="scalar", **kw).x)


@pytest.mark.parametrize("kernel", ["scalar", "blocked"])
def test_one_thread_and_ranges_on_threads_give_the_same_bits(monkeypatch, kernel):
    """A batch in the calling thread, and in ranges (one sample, one block) on 3 threads: same bits,
    one compiled entry for both (the numba builds; the C builds: tests/test_cloop.py, tests/test_cblocked.py)."""
    from robustctl.engine import kernels
    monkeypatch.setenv("ROBUSTCTL_SCALAR", "numba")
    monkeypatch.setenv("ROBUSTCTL_BLOCKED", "numba")
    sim = _sim_module()
    plants = [Quadrotor(b=(0.3 + 0.01 * i, 0.5, 0.7, 0.6)) for i in range(150)]
    x0 = np.array([X0_Q] * 150)
    x0[149, 0] = 2e3                                           # one sample stops at once (DIVERGED)
    kw = dict(KW, t_final=0.3, divergence_limit=1e3)
    calls = []
    prepare = kernels.Kernel.prepare
    monkeypatch.setattr(kernels.Kernel, "prepare", lambda self, fn, *a: calls.append(fn) or prepare(self, fn, *a))
    monkeypatch.setattr(sim, "PARALLEL_MIN_WORK", 10**12)
    one = rc.simulate(plants, RiseQuadrotor(), x0, kernel=kernel, **kw)
    monkeypatch.setattr(sim, "PARALLEL_MIN_WORK", 1)
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 3)
    ranges = []
    run = sim._on_threads
    monkeypatch.setattr(sim, "_on_threads", lambda call, n, per: ranges.append((n, per)) or run(call, n, per))
    many = rc.simulate(plants, RiseQuadrotor(), x0, kernel=kernel, **kw)
    from robustctl.engine.blocked import BLOCK
    assert ranges == ([(150, 13)] if kernel == "scalar" else [(-(-150 // BLOCK), 1)])    # ranges of samples, or blocks
    assert set(calls) == {"tabulate", "run_range" if kernel == "scalar" else "run_blocks"}
    assert one.status[149] != 0 and (one.status[:149] == 0).all()
    for name in ("x", "u", "v", "z", "u_peak", "status", "t_fail"):
        assert np.array_equal(getattr(one, name), getattr(many, name), equal_nan=True), name


def test_unknown_kernel_in_the_environment_is_refused(monkeypatch):
    from robustctl.errors import RobustCtlError
    monkeypatch.setenv("ROBUSTCTL_KERNEL", "fast")
    with pytest.raises(RobustCtlError, match="ROBUSTCTL_KERNEL.*auto, scalar or blocked"):
        rc.simulate(Quadrotor(), RiseQuadrotor(), X0_Q, **KW)


# -- the generated loop (engine/blockgen.py): per-block safe reruns, every tableau, the vector width --

def test_a_sample_keeps_its_bits_whichever_form_of_cos_its_block_ran():
    """Block 0 within +-3 rad (the small forms throughout), block 1 with one sample at 6 rad (its
    periods run again with the full reduction), block 2 with one at 3e6 rad (the safe kernel's
    rerun): each block the same bits as alone, each sample as alone, and only block 2 reruns."""
    from robustctl.engine.blocked import BLOCK as B
    sim = _sim_module()
    law = StateFeedback(K=[[1.0, 2.0]])
    kw = dict(t_final=0.05, Ts=1e-3, seed=1, kernel="blocked")
    ws = [1.0] * B + [1.0] * 5 + [20.0] + [1.0] * (B - 6) + [1.0] * 3 + [1e7] + [1.0] * 6
    x0 = np.tile([[0.3, 0.0]], (len(ws), 1))
    plants = [FarCos(w=w) for w in ws]
    rc.simulate(plants[:B], law, x0[:B], **kw)
    memo = _blocked_memo(sim, 0, FarCos)
    _count_reruns(sim, memo, calls := [])
    rc.simulate(plants[:B], law, x0[:B], **kw)
    assert calls == []
    batch = rc.simulate(plants, law, x0, **kw)
    assert calls == [1] and np.isfinite(batch.x).all() and batch.info["reruns"] == {"safe": 1}
    for b in range(3):
        part = slice(b * B, (b + 1) * B)
        alone = rc.simulate(plants[part], law, x0[part], seeds=batch.seeds[part], **{**kw, "seed": None})
        assert np.array_equal(batch.x[part], alone.x), b
    one = rc.simulate(plants[B + 5], law, x0[B + 5], seeds=batch.seeds[B + 5:B + 6], **{**kw, "seed": None})
    assert np.array_equal(batch.x[B + 5], one.x[0])          # the 6 rad sample alone
    near = rc.simulate(plants[B + 6], law, x0[B + 6], seeds=batch.seeds[B + 6:B + 7], **{**kw, "seed": None})
    assert np.array_equal(batch.x[B + 6], near.x[0])         # its neighbour, alone: the small forms throughout


def test_only_the_flagged_block_reruns_with_the_safe_variant():
    """A far cos argument in block 1 of 3: that block runs safe, blocks 0 and 2 keep the fast kernel's bits."""
    from robustctl.engine.blocked import BLOCK as B
    law = StateFeedback(K=[[1.0, 2.0]])
    kw = dict(t_final=0.05, Ts=1e-3, seed=1, kernel="blocked")
    ws = [1.0] * B + [1.0] * 10 + [1e7] + [1.0] * (B - 11) + [1.0] * 20
    x0 = np.tile([[0.3, 0.0]], (len(ws), 1))
    batch = rc.simulate([FarCos(w=w) for w in ws], law, x0, **kw)
    assert np.isfinite(batch.x).all()
    near = rc.simulate([FarCos(w=1.0)] * B, law, x0[:B], seeds=batch.seeds[:B], **{**kw, "seed": None})
    assert np.array_equal(batch.x[:B], near.x) and np.array_equal(batch.x[2 * B:], near.x[:20])
    far = rc.simulate([FarCos(w=w) for w in ws[B:2 * B]], law, x0[B:2 * B], seeds=batch.seeds[B:2 * B],
                      **{**kw, "seed": None})
    assert np.array_equal(batch.x[B:2 * B], far.x)


def runaway_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0] + d[1] - x[0] / math.cosh(p.w * x[0]) ** 2      # cosh overflows to inf: the term is 0


@dataclass(frozen=True)
class Runaway(rc.Plant):
    """A plant whose own arithmetic overflows (cosh(1000 x) = inf for x > 0.71), as the Chapter 3 law's
    cosh(z) ** 2 on a cart that runs away."""

    w: float = 1000.0
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(runaway_deriv)


def test_a_components_own_overflow_does_not_trigger_the_safe_rerun():
    """The overflow flag alone (inf from cosh, then divided by) is ordinary arithmetic: only an
    out-of-range sin or cos, which raises it with the invalid-operation flag, reruns a block."""
    sim = _sim_module()
    law = StateFeedback(K=[[1.0, 2.0]])
    x0 = np.tile([[0.9, 0.0]], (40, 1))
    kw = dict(t_final=0.05, Ts=1e-3, seed=1, kernel="blocked")
    rc.simulate([Runaway()] * 40, law, x0, **kw)
    memo = _blocked_memo(sim, 0, Runaway)
    _count_reruns(sim, memo, calls := [])
    res = rc.simulate([Runaway()] * 40, law, x0, **kw)
    assert not calls and res.info["reruns"] == {} and res.info["kernel"] == "blocked"
    assert np.isfinite(res.x).all() and (res.status == 0).all()
    np.testing.assert_allclose(res.x, rc.simulate([Runaway()] * 40, law, x0, **{**kw, "kernel": "scalar"}).x,
                               rtol=1e-12, atol=1e-15)


def test_the_sign_law_does_not_trigger_the_safe_rerun():
    """SmcQuadrotor's sign law divides by its boundary layer only where the saturation is used."""
    sim = _sim_module()
    plants = [Quadrotor(b=tuple(r)) for r in np.random.default_rng(6).uniform(0.5, 1.0, (70, 4))]
    rc.simulate(plants, SmcQuadrotor(), X0_Q, kernel="blocked", **KW)
    memo = _blocked_memo(sim, 1, SmcQuadrotor)
    _count_reruns(sim, memo, calls := [])
    res = rc.simulate(plants, SmcQuadrotor(), X0_Q, kernel="blocked", **KW)
    assert not calls and res.info["kernel"] == "blocked"
    ref = rc.simulate(plants, SmcQuadrotor(), X0_Q, kernel="scalar", **KW)
    assert (ref.status == res.status).all()


@pytest.mark.parametrize("method", ["euler", "heun", "rk3", "rk4"])
def test_the_generated_loop_matches_scalar_for_every_tableau(method):
    from robustctl.plants.linear import LinearPlant
    p = LinearPlant(A=[[0, 1], [-2, -0.3]], B=[[0], [1]])
    x0 = np.random.default_rng(7).normal(size=(70, 2))
    kw = dict(t_final=1.0, Ts=1e-2, substeps=2, method=method, noise=rc.GaussianNoise(std=(0.0, 0.2)), seed=3)
    a = rc.simulate(p, StateFeedback(K=[[3.0, 1.0]]), x0, kernel="scalar", **kw)
    b = rc.simulate(p, StateFeedback(K=[[3.0, 1.0]]), x0, kernel="blocked", **kw)
    np.testing.assert_allclose(b.x, a.x, rtol=1e-9, atol=1e-12)


_WIDTH = """
import sys, numpy as np, robustctl as rc, robustctl._cpu as cpu
from robustctl.plants.linear import LinearPlant
from robustctl.controllers.state_feedback import StateFeedback
p = LinearPlant(A=[[0, 1], [-2, -0.3]], B=[[0], [1]])
r = rc.simulate(p, StateFeedback(K=[[3.0, 1.0]]), np.ones((70, 2)), t_final=0.5, Ts=1e-2, kernel="blocked",
                noise=rc.GaussianNoise(std=(0.0, 0.2)), seed=3)
np.save(sys.argv[1], r.x)
print(cpu.STATE)
"""


def test_vector_width_changes_no_bits(tmp_path):
    import os
    import subprocess
    import sys
    got, states = [], []
    for width in ("256", "auto"):
        env = {**os.environ, "ROBUSTCTL_VECTOR_WIDTH": width, "ROBUSTCTL_CACHE_DIR": str(tmp_path / width)}
        env.pop("NUMBA_CPU_FEATURES", None)
        out = subprocess.run([sys.executable, "-c", _WIDTH, str(tmp_path / f"{width}.npy")], env=env, check=True,
                             capture_output=True, text=True).stdout.splitlines()
        states.append(out[-1].strip())       # robustctl._cpu.STATE: a line that may hold spaces
        got.append(np.load(tmp_path / f"{width}.npy"))
    assert states[0] == "ROBUSTCTL_VECTOR_WIDTH=256" and states[1] in ("512", "no AVX-512")
    assert np.array_equal(got[0], got[1])


def test_allocating_components_run_on_the_scalar_kernel_quietly_in_a_study():
    """The cart-pole's plant and law make arrays in the time loop: a study that asks for the blocked kernel
    (default_kernel) runs them on the scalar one without a warning, with the scalar kernel's bits, and a
    sample gives the same bits alone and in the batch."""
    from robustctl.controllers.sequential_smc_cartpole import SequentialSmcCartPole
    from robustctl.engine.simulate import default_kernel
    from robustctl.plants.cartpole import CartPole
    x0 = np.random.default_rng(8).uniform(-0.1, 0.1, (70, 4))
    kw = dict(t_final=1.0, Ts=1e-3, record_every=10, seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", BlockedFallback)
        with default_kernel("blocked"):
            batch = rc.simulate(CartPole(), SequentialSmcCartPole(), x0, **kw)
    assert batch.info["kernel"] == "scalar"
    alone = rc.simulate(CartPole(), SequentialSmcCartPole(), x0[66], seeds=[batch.seeds[66]],
                        **{k: v for k, v in kw.items() if k != "seed"})
    assert np.array_equal(alone.x[0], batch.x[66], equal_nan=True)
    ref = rc.simulate(CartPole(), SequentialSmcCartPole(), x0, kernel="scalar", **kw)
    assert np.array_equal(ref.x, batch.x, equal_nan=True)


def _scaled(v, m):
    m = 2.0 * m                      # reassigns its parameter: the field arrives as a plain value
    return v / m


def _spring(x, k, c, j):
    return -(k if j == 0 else c) * x[j] / (k if j == 1 else c)


def recip_deriv(t, x, u, d, p, dx):
    k, c = p.k, p.c                  # tuple alias of fields
    dx[0] = x[1]
    dx[1] = _spring(x, k, c, 0) + _spring(x, k, c, 1) + (u[0] + d[1]) / p.m + _scaled(x[0], p.m)


@dataclass(frozen=True)
class RecipPlant(rc.Plant):
    """Divisions by fields: directly, through helper arguments and aliases, in a choice between
    fields, and in a helper that reassigns its parameter."""

    m: float = 2.0
    k: float = 3.0
    c: float = 0.5
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(recip_deriv)


def test_divisions_by_parameters_become_reciprocal_rows():
    text, _, recips, _ = lanes.generate({"plant_deriv": recip_deriv}, {"p": lanes.Layout(RecipPlant().record_dtype())},
                                     {"nx": 2, "nu": 1, "nz": 0, "nd": 2}, 64)
    assert sorted(recips["p"]) == [0, 1, 2]                        # m, k, c: the float table's offsets
    assert "_rc_R_p" in text and "/ _rc_F_p" not in text
    assert "v / m" in text                                         # the reassigned parameter still divides
    law = StateFeedback(K=[[1.0, 2.0]])
    plants = [RecipPlant(m=m) for m in np.linspace(0.5, 3.0, 70)]
    kw = dict(t_final=2.0, Ts=1e-3, noise=rc.GaussianNoise(std=(0.0, 0.3)), seed=3, record_every=100)
    a = rc.simulate(plants, law, [1.0, 0.0], kernel="scalar", **kw)
    b = rc.simulate(plants, law, [1.0, 0.0], kernel="blocked", **kw)
    assert b.info["kernel"] == "blocked" and (a.status == b.status).all()
    np.testing.assert_allclose(b.x, a.x, rtol=1e-12, atol=1e-14)   # one more rounding per division, no more
    one = rc.simulate(plants[41], law, [1.0, 0.0], kernel="blocked", seeds=[b.seeds[41]], **{**kw, "seed": 0})
    np.testing.assert_array_equal(one.x[0], b.x[41])               # and a sample's bits alone = in the batch


def test_the_generated_module_names_each_row_of_its_parameter_tables():
    """The blocked kernel's kernel.py carries the field-to-row map of every table it indexes, reciprocals
    included: a reader can tell which parameter `_rc_F_c[(10 + j) * 32 + _rc_j]` is; so does its C build's
    kernel.c, as a comment before the code (and nothing of the code itself)."""
    import os
    sim = _sim_module()
    rc.simulate([Quadrotor(b=(0.8, 0.5, 0.7, 0.6))] * 2, RiseQuadrotor(beta=(1.5, 1.0, 1.0, 1.0)), X0_Q,
                kernel="blocked", **dict(KW, t_final=0.01))
    memo = _blocked_memo(sim, 1, RiseQuadrotor)
    fast = sim._BLOCKED[memo][0]()                                  # the numba build (made, not compiled)
    text = fast.generated[0] if fast.folder is None else open(os.path.join(fast.folder, "kernel.py")).read()
    assert "#   _rc_F_c row 6-9: k1 [4]" in text and "#   _rc_F_c row 10-13: beta [4]" in text
    assert "#   _rc_F_p row 6-9: b [4]" in text and "#   _rc_R_c row 0: 1 / nominal.m" in text
    from robustctl.engine import cblocked, cloop
    if cloop.compiler() is not None:
        c = cblocked.source(sim._BLOCKED[memo][3]("fast")[0], sim._BLOCKED[memo][3]("fast")[1], {"nx": 8, "nu": 4,
                            "nz": 12, "nr": 8, "nd": 4})
        notes = c[c.index("/*\n * parameter tables"):c.index(" */\n#include")]
        assert " *   _rc_F_c row 10-13: beta [4]" in notes and " *   _rc_R_c row 0: 1 / nominal.m" in notes
        assert " * from " not in notes and "def " not in notes         # the map alone
