"""The C build of the scalar loop (engine/cloop.py): the numba kernel's bits, cached under a key from the
source (``__main__`` components included), numba where no compiler or no translation, and a sample's
bits independent of the batch size under the default kernel choice."""
import os
import shutil
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import robustctl as rc
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.engine import cloop
from robustctl.plants.quadrotor import Quadrotor, QuadrotorSignFlip
from robustctl.references.ramp_sine import quadrotor_trajectory

from builds import FIELDS, both, same  # noqa: E402,F401 (tests/builds.py)

pytestmark = pytest.mark.skipif(cloop.compiler() is None, reason="no C compiler")

X0_Q = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
def _both(monkeypatch, *args, **kw):
    """(C build, numba build) of the same run."""
    return both(monkeypatch, "scalar", *args, **kw)


_same = same


def test_c_build_gives_the_numba_kernels_bits_with_every_phase_in_use(monkeypatch):
    """Gaussian disturbance held over 3 periods, sensor noise and a 2-period delay, saturation and a rate
    limit that bind, 3 substeps of a 3-stage tableau, a sample that diverges, per-sample plants."""
    plants = [Quadrotor(b=(0.8 - 0.05 * i, 0.5, 0.7, 0.6)) for i in range(4)]
    x0 = np.array([X0_Q] * 4)
    x0[3, 1] = 50.0                                               # diverges at once
    kw = dict(t_final=0.4, Ts=2e-3, reference=quadrotor_trajectory(), substeps=3, method="rk3",
              noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5), every=3), sensor=rc.Sensor(noise_std=1e-3, delay=2),
              limits=rc.Limits(umin=-60.0, umax=90.0, rate=2e3), divergence_limit=40.0, seed=11)
    c, n = _both(monkeypatch, plants, RiseQuadrotor(k1=(2.0, 6.0, 3.0, 3.0)), x0, **kw)
    assert c.info["build"] == "c" and n.info["build"] == "numba"
    assert c.status[3] != 0 and (c.status[:3] == 0).all()
    assert (np.abs(c.u[:3]) >= 89.9).any() and np.nanmax(np.abs(np.diff(c.u[0], axis=0))) <= 2e3 * 2e-3 + 1e-12
    _same(c, n)


def test_c_build_matches_numba_on_a_law_that_allocates_a_plant_with_outputs_and_a_lagged_plant(monkeypatch):
    from robustctl.controllers.sequential_smc_cartpole import SequentialSmcCartPole
    from robustctl.plants.cartpole import CartPole
    from robustctl.plants.lagged import lagged
    c, n = _both(monkeypatch, CartPole(), SequentialSmcCartPole(), [0.1, 0.2, 0.0, 0.0], t_final=1.0, Ts=1e-3)
    _same(c, n)
    quad = lagged(Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), tau=0.01)
    c, n = _both(monkeypatch, quad, RiseQuadrotor(), quad.lagged_x0(X0_Q), t_final=0.3, Ts=1e-3,
                 reference=quadrotor_trajectory())
    assert c.info["build"] == "c"
    _same(c, n)


def test_sign_flip_plant_and_an_observed_law_translate(monkeypatch):
    from robustctl.controllers.observed import observed
    from robustctl.controllers.twisting import Twisting
    from robustctl.estimators.levant import LevantDifferentiator
    from robustctl.plants.double_integrator import DoubleIntegrator
    p = QuadrotorSignFlip(b=(0.8, 0.5, 0.7, 0.6), b_after=(-0.8, 0.5, -0.7, 0.6), t_flip=0.15)
    c, n = _both(monkeypatch, p, RiseQuadrotor(), X0_Q, t_final=0.3, Ts=1e-3, reference=quadrotor_trajectory())
    assert c.info["build"] == "c"
    _same(c, n)
    law = observed(LevantDifferentiator(n=1, order=1, L=20.0), Twisting(n=1, r1=7.0, r2=3.0))
    c, n = _both(monkeypatch, DoubleIntegrator(), law, [1.0, -0.5], t_final=2.0, Ts=1e-3)
    assert c.info["build"] == "c"
    _same(c, n)


def test_no_compiler_and_an_untranslatable_law_run_on_numba_with_the_same_bits(monkeypatch):
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.state_feedback import StateFeedback
    args = (Pendulum(), StateFeedback(K=[[8.0, 2.5]]), [0.7, 0.0])
    kw = dict(t_final=1.0, Ts=1e-3)
    ref = rc.simulate(*args, **kw)
    monkeypatch.setattr(cloop, "_CC", [None])                 # as with ROBUSTCTL_CC=none
    monkeypatch.setattr(cloop, "_BUILT", {})
    none = rc.simulate(*args, **kw)
    assert (ref.info["build"], none.info["build"]) == ("c", "numba")
    _same(ref, none)


_SCRIPT = textwrap.dedent('''
    import json, os, sys
    from dataclasses import dataclass
    import robustctl as rc

    def deriv(t, x, u, d, p, dx):
        dx[0] = x[1]
        dx[1] = -p.w * p.w * x[0] + u[0]

    def step(t, Ts, y, r, c, z, u, znew):
        u[0] = -c.k * y[1] - GAIN * y[0]

    GAIN = float(sys.argv[1])

    @dataclass(frozen=True)
    class Spring(rc.Plant):
        w: float = 2.0
        state_names = ("q", "qd")
        input_names = ("f",)
        deriv = staticmethod(deriv)

    @dataclass(frozen=True)
    class Damp(rc.Controller):
        k: float = 3.0
        nu, ny = 1, 2
        step = staticmethod(step)

    res = rc.simulate(Spring(), Damp(), [1.0, 0.0], t_final=1.0, Ts=1e-3)
    print(json.dumps({"build": res.info["build"], "x": res.x[0, -1].tolist()}))
''')


def test_main_defined_components_are_cached_on_disk_across_processes(tmp_path):
    script = tmp_path / "user.py"
    script.write_text(_SCRIPT)
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("ROBUSTCTL_SCALAR", None)

    def run(gain):
        out = subprocess.run([sys.executable, str(script), str(gain)], env=env, capture_output=True, text=True,
                             check=True).stdout
        folders = sorted(p.name for p in (tmp_path / "cache" / "kernels").iterdir() if p.name.startswith("cloop-"))
        import json
        return json.loads(out.splitlines()[-1]), folders

    a, f1 = run(4.0)
    b, f2 = run(4.0)                          # a second process: the same file, loaded, nothing compiled
    c, f3 = run(5.0)                          # a global the step reads changed: another key
    assert a["build"] == "c" and a == b and f1 == f2 and len(f1) == 1
    assert len(f3) == 2 and c["x"] != a["x"]
    folder = tmp_path / "cache" / "kernels" / f1[0]
    assert "4.0" in (folder / "kernel.c").read_text()


@pytest.mark.parametrize("n", [1, 300, 3000])
def test_sample_zero_has_the_same_bits_at_every_batch_size_under_the_default_kernel(n):
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.smc import SlidingMode
    plants = [Pendulum(a=1.0 + 0.001 * i) for i in range(n)]
    kw = dict(t_final=0.5, Ts=1e-3, noise=rc.GaussianNoise(std=0.3), seed=7)
    res = rc.simulate(plants, SlidingMode(s1=3.0, k=4.0), [0.5, 0.0], **kw)
    alone = rc.simulate(plants[0], SlidingMode(s1=3.0, k=4.0), [0.5, 0.0], seeds=res.seeds[:1],
                        **{k: v for k, v in kw.items() if k != "seed"})
    assert res.info["kernel"] == "scalar"
    for name in ("x", "u", "z", "u_peak"):
        assert np.array_equal(getattr(res, name)[:1], getattr(alone, name), equal_nan=True), name


def test_cache_info_lists_and_clear_removes_c_builds(tmp_path, monkeypatch, capsys):
    from robustctl.engine import kernels
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.state_feedback import StateFeedback
    monkeypatch.setenv("ROBUSTCTL_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(cloop, "_BUILT", {})
    monkeypatch.setattr(cloop, "_LOADED", {})
    rc.simulate(Pendulum(), StateFeedback(K=[[8.0, 2.5]]), [0.7, 0.0], t_final=0.1, Ts=1e-3)
    names = [k["name"] for k in kernels.cache_info()["kernels"]]
    assert any(n.startswith("cloop-") for n in names)
    assert all(k["foreign"] is None for k in kernels.cache_info()["kernels"] if k["name"].startswith("cloop-"))
    from robustctl.cli import main
    main(["cache", "info"])
    head = capsys.readouterr().out.splitlines()[0]
    n = sum(1 for p in (tmp_path / "kernels").iterdir() if not p.name.startswith("engine-"))
    c = sum(1 for p in (tmp_path / "kernels").iterdir() if p.name.startswith("cloop-"))
    assert f"({n} kernels, {c} of them C builds," in head and c >= 1
    n, left = kernels.clear_cache()
    assert n >= 1 and not left
    assert not any(p.name.startswith("cloop-") for p in (tmp_path / "kernels").iterdir())


# ---- powers: numba's code does not call pow for an integer exponent (exponentiation by squaring) nor for the
# constant operands LLVM rewrites (2**n base: exp2; 0.5: sqrt; -1.0: reciprocal); the C library's pow differs
# from those in the last bit, so the translation must compute what numba computes
def _pow_deriv(t, x, u, d, p, dx):
    a = abs(x[0]) + 0.37
    dx[0] = -0.5 * x[0] + u[0]
    dx[1] = a ** 3 - a ** -2 + a ** p.n + a ** 5 - a ** 0.5 + math.pow(a, 0.5)
    dx[2] = 2.0 ** (-a) + 0.5 ** a + 4 ** (-a) + a ** -1.0 + a ** 1.5 + math.pow(2.0, -a)


def _pow_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -2.0 * y[0] + 0.01 * (y[1] ** 3) - 0.001 * y[2] ** -1


import math  # noqa: E402
from dataclasses import dataclass  # noqa: E402


@dataclass(frozen=True)
class _PowPlant(rc.Plant):
    n: int = 7
    state_names = ("a", "b", "c")
    input_names = ("f",)
    deriv = staticmethod(_pow_deriv)


@dataclass(frozen=True)
class _PowLaw(rc.Controller):
    nu, ny = 1, 3
    step = staticmethod(_pow_step)


def test_powers_give_the_numba_kernels_bits(monkeypatch):
    x0 = np.array([[0.9, 1.3, 2.1], [-1.7, 0.4, 3.3], [0.05, -2.0, 1.0]])
    c, n = _both(monkeypatch, _PowPlant(), _PowLaw(), x0, t_final=0.5, Ts=1e-3, method="rk4")
    assert c.info["build"] == "c"
    _same(c, n)


_BIG = textwrap.dedent('''
    import sys
    from dataclasses import dataclass
    import numpy as np
    import robustctl as rc
    NX = 150000

    def deriv(t, x, u, d, p, dx):
        for j in range(x.shape[0]):
            dx[j] = -p.a * x[j] + u[0]

    def step(t, Ts, y, r, c, z, u, znew):
        u[0] = -c.k * y[0]

    @dataclass(frozen=True)
    class Chain(rc.Plant):
        a: float = 1.0
        state_names = tuple(f"x{i}" for i in range(NX))
        input_names = ("f",)
        deriv = staticmethod(deriv)

    @dataclass(frozen=True)
    class Gain(rc.Controller):
        k: float = 1.0
        nu, ny = 1, NX
        step = staticmethod(step)

    res = rc.simulate(Chain(), Gain(), np.ones(NX), t_final=0.002, Ts=1e-3, record_every=2)
    print(res.info["build"], int(res.status[0]), repr(float(res.x[0, -1, -1])))
''')


def test_a_large_state_runs_on_the_c_build_without_overflowing_the_stack(tmp_path):
    """150 000 states: the C loop's per-sample vectors (about 8 MB with rk4's stages) live on the heap."""
    script = tmp_path / "big.py"
    script.write_text(_BIG)
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("ROBUSTCTL_SCALAR", None)
    r = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    build, status, last = r.stdout.split()
    assert (build, status) == ("c", "0") and 0.99 < float(last) < 1.0


def test_a_failed_compile_leaves_a_folder_cache_clear_removes_and_temporaries_it_recognises(tmp_path, monkeypatch):
    """The compiler fails (``ROBUSTCTL_CC=false``, or a process killed mid-compile): the folder carries the
    marker, its temporaries the names `cache clear` treats as leftovers, and the run is numba's."""
    from robustctl.engine import kernels
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.state_feedback import StateFeedback
    monkeypatch.setenv("ROBUSTCTL_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(cloop, "_BUILT", {})
    monkeypatch.setattr(cloop, "_LOADED", {})
    monkeypatch.setattr(cloop, "_CC", [["false"]])
    seen = []
    real = cloop._compile

    def spy(cmd, src, out, extra=(), cflags=cloop.CFLAGS):
        seen.extend([src.name, out.name])
        real(cmd, src, out, extra, cflags)
    monkeypatch.setattr(cloop, "_compile", spy)
    res = rc.simulate(Pendulum(), StateFeedback(K=[[8.0, 2.5]]), [0.7, 0.0], t_final=0.05, Ts=1e-3)
    assert res.info["build"] == "numba"
    assert seen and all(kernels._TEMPORARY.fullmatch(n) for n in seen), seen
    entries = [k for k in kernels.cache_info()["kernels"] if k["name"].startswith("cloop-")]
    assert entries and all(k["foreign"] is None for k in entries), entries
    kernels.clear_cache()
    assert not any(p.name.startswith("cloop-") for p in (tmp_path / "kernels").iterdir())


# ---- a division by zero stops its sample (status RAISED), on both builds, and only that sample
def _inv_step(t, Ts, y, r, c, z, u, znew):
    u[0] = c.k / y[0] + 1.0 / (y[1] + 2.0)


@dataclass(frozen=True)
class _InvLaw(rc.Controller):
    k: float = -1.0
    nu, ny = 1, 2
    step = staticmethod(_inv_step)


def _powneg_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0] + 1e-3 * x[0] ** -2


@dataclass(frozen=True)
class _PowNegPlant(rc.Plant):
    state_names = ("q", "qd")
    input_names = ("f",)
    deriv = staticmethod(_powneg_deriv)


def _tz_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0] - 0.5 * x[1] + 1e-3 / (t - p.tz)        # divides by zero at a stage time t = tz


@dataclass(frozen=True)
class _TzPlant(rc.Plant):
    tz: float = -1.0
    state_names = ("q", "qd")
    input_names = ("f",)
    deriv = staticmethod(_tz_deriv)


def _tz_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -2.0 * y[0] - y[1] + 1e-3 / (t - c.tz)      # divides by zero at a period t = tz


@dataclass(frozen=True)
class _TzLaw(rc.Controller):
    tz: float = -1.0
    nu, ny = 1, 2
    step = staticmethod(_tz_step)


def test_a_division_by_zero_stops_only_its_sample_at_the_phase_that_raised(monkeypatch):
    """Ts = 0.25, RK4: sample 1's plant divides by zero at the midpoint stage of period 2 (t = 0.625), so its
    records of periods 0-2 stand and it fails at 0.75; sample 2's law at period 2 (t = 0.5: records 0-1, fails
    at 0.5); sample 3's law at period 0. Sample 0 runs on, with the bits it has alone; both builds agree."""
    plants = [_TzPlant(), _TzPlant(tz=0.625), _TzPlant(), _TzPlant()]
    laws = [_TzLaw(), _TzLaw(), _TzLaw(tz=0.5), _TzLaw(tz=0.0)]
    x0 = [[1.0, 0.0], [0.5, 0.5], [-1.0, 0.25], [0.25, -1.0]]
    kw = dict(t_final=1.5, Ts=0.25)
    c, n = _both(monkeypatch, plants, laws, x0, **kw)
    assert c.info["build"] == "c" and n.info["build"] == "numba"
    _same(c, n)
    assert list(c.status) == [rc.Status.OK, rc.Status.RAISED, rc.Status.RAISED, rc.Status.RAISED]
    assert np.isnan(c.t_fail[0]) and list(c.t_fail[1:]) == [0.75, 0.5, 0.0]
    recorded = np.isfinite(c.u[:, :, 0]).sum(axis=1)          # periods 0 .. 6
    assert list(recorded) == [7, 3, 2, 0]
    alone, _ = _both(monkeypatch, plants[0], laws[0], x0[:1], **kw)
    for name in FIELDS:
        assert np.array_equal(getattr(alone, name)[0], getattr(c, name)[0], equal_nan=True), name
    from robustctl.controllers.state_feedback import StateFeedback
    from robustctl.plants.double_integrator import DoubleIntegrator
    # a negative integer power of zero (C: rc_powi) and a law's division by zero at k = 0, per sample
    kw = dict(t_final=0.05, Ts=1e-3)
    for plant, law, x0 in ((DoubleIntegrator(), _InvLaw(), [[0.5, 0.0], [0.0, 0.0]]),
                           (_PowNegPlant(), StateFeedback(K=[[1.0, 1.0]]), [[0.5, 1.0], [0.0, 1.0]])):
        c, n = _both(monkeypatch, plant, law, x0, **kw)
        _same(c, n)
        assert list(c.status) == [rc.Status.OK, rc.Status.RAISED], (plant, c.status)
        assert c.t_fail[1] == (0.0 if isinstance(law, _InvLaw) else 1e-3)
    c, n = _both(monkeypatch, DoubleIntegrator(), _InvLaw(), [[0.5, 0.0], [-0.25, 1.0]], **kw)   # no zero: inf-free
    assert c.info["build"] == "c" and (c.status == 0).all()
    _same(c, n)


def _tz_aug_step(t, Ts, y, r, c, z, u, znew):
    u[0] = 1e-3
    u[0] /= t - c.tz                                      # /= checks its divisor as / does
    n = 0
    for j in range(c.n):                                 # a bound beyond a C int: numba's int64
        n += 1
    u[0] += -2.0 * y[0] - y[1] + 1e-4 * n


@dataclass(frozen=True)
class _TzAugLaw(rc.Controller):
    tz: float = -1.0
    n: int = 2
    nu, ny = 1, 2
    step = staticmethod(_tz_aug_step)


def test_augmented_division_by_zero_and_64_bit_loop_bounds_on_both_builds(monkeypatch):
    laws = [_TzAugLaw(), _TzAugLaw(tz=0.5), _TzAugLaw(n=-(2 ** 32) + 3)]
    c, n = _both(monkeypatch, _TzPlant(), laws, [[1.0, 0.0], [0.5, 0.5], [1.0, 0.0]], t_final=1.5, Ts=0.25)
    assert c.info["build"] == "c"
    _same(c, n)
    assert list(c.status) == [rc.Status.OK, rc.Status.RAISED, rc.Status.OK] and c.t_fail[1] == 0.5
    assert c.u[0, 0, 0] - c.u[2, 0, 0] == pytest.approx(2e-4)      # sample 2's loop ran 0 times, sample 0's twice
    assert np.isfinite(c.u[1, :2]).all() and np.isnan(c.u[1, 2:]).all()


def _tz_ref(t, p, out):
    out[0] = 1e-3 / (t - p.tz)


@dataclass(frozen=True)
class _TzRef(rc.Reference):
    tz: float = -1.0
    nr = 1
    ref = staticmethod(_tz_ref)


def _track_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -2.0 * (y[0] - r[0]) - y[1]


@dataclass(frozen=True)
class _Track(rc.Controller):
    nu, ny, nr = 1, 2, 1
    step = staticmethod(_track_step)


def test_a_reference_that_divides_by_zero_stops_the_run_naming_it(monkeypatch):
    """The reference is one table for every sample: its division by zero is the run's error, on every build."""
    for kernel, env in (("scalar", "ROBUSTCTL_SCALAR"), ("blocked", "ROBUSTCTL_BLOCKED")):
        for build in ("c", "numba"):
            monkeypatch.setenv(env, build)
            with pytest.raises(ZeroDivisionError, match="the reference _TzRef divided by zero on the period grid"):
                rc.simulate(_TzPlant(), _Track(), [[1.0, 0.0]], t_final=1.5, Ts=0.25, reference=_TzRef(tz=0.5),
                            kernel=kernel)
            monkeypatch.delenv(env)


def _tzo_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0] - 0.5 * x[1]


def _tzo_output(t, x, u, p, y):
    y[0] = x[0] + 1e-3 / (t - p.tz)                      # the measurement divides by zero at t = tz
    y[1] = x[1]


@dataclass(frozen=True)
class _TzOutputPlant(rc.Plant):
    tz: float = -1.0
    state_names = ("q", "qd")
    input_names = ("f",)
    output_names = ("yq", "yqd")
    deriv = staticmethod(_tzo_deriv)
    output = staticmethod(_tzo_output)


@pytest.mark.parametrize("build", ["c", "numba"])
def test_the_open_loop_step_api_stops_only_the_sample_whose_plant_divides_by_zero(monkeypatch, build):
    """advance: sample 1's plant raises in the third of three substeps of period 2 (stage time 0.5 + 2h); it
    stops there, at x_2, steps 2. observe: sample 1's output raises at period 2 (t = 0.5); it reads NaN and
    stops with RAISED at 0.5. Sample 0 runs on in both. On the step API's C build and on its numba build."""
    from robustctl.engine.stepping import open_loop
    if build == "numba":
        monkeypatch.setenv("ROBUSTCTL_SCALAR", "numba")
    h = 0.25 / 3
    ol = open_loop(plant=[_TzPlant(), _TzPlant(tz=0.5 + 2 * h)], controller=_TzLaw(), x0=[[1.0, 0.0], [0.5, 0.5]],
                   t_final=1.5, Ts=0.25, substeps=3)
    for k in range(4):
        ol.advance(np.zeros((2, 1)))
        if k == 1:
            x2 = ol.x[1].copy()
    assert list(ol.status) == [rc.Status.OK, rc.Status.RAISED]
    assert list(ol.steps) == [4, 2] and np.isnan(ol.t_fail[0]) and ol.t_fail[1] == 0.75
    assert np.array_equal(ol.x[1], x2)
    ol = open_loop(plant=[_TzOutputPlant(), _TzOutputPlant(tz=0.5)], controller=_TzLaw(),
                   x0=[[1.0, 0.0], [0.5, 0.5]], t_final=1.5, Ts=0.25)
    for k in range(4):
        y = ol.observe().copy()
        ol.advance(np.zeros((2, 1)))
        assert np.isfinite(y[0]).all() and np.isnan(y[1]).all() == (k >= 2)
    assert list(ol.status) == [rc.Status.OK, rc.Status.RAISED] and ol.t_fail[1] == 0.5
    assert list(ol.steps) == [4, 2] and ol.build == build


def test_the_step_api_c_build_gives_its_numba_builds_bits(monkeypatch):
    """The open-loop step API on the C build (loop.observe_one / advance_one translated) and on numba, fed the
    same commands: every state, measurement, status and failure time to the bit, with a held Gaussian
    disturbance, sensor noise and a 2-period delay, a saturation and a rate limit that bind, 3 substeps of
    a 3-stage tableau, per-sample plants, one sample that diverges and samples stepped one by one."""
    from robustctl.engine.stepping import open_loop
    plants = [Quadrotor(b=(0.8 - 0.05 * i, 0.5, 0.7, 0.6)) for i in range(4)]
    x0 = np.array([X0_Q] * 4)
    x0[3, 5] = 30.0                                          # beyond the divergence limit after period 0
    kw = dict(plant=plants, controller=RiseQuadrotor(), x0=x0, t_final=0.1, Ts=2e-3, reference=quadrotor_trajectory(),
              substeps=3, method="rk3", noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5), every=3),
              sensor=rc.Sensor(noise_std=1e-3, delay=2), limits=rc.Limits(umin=-15.0, umax=20.0, rate=2e3),
              divergence_limit=20.0, seed=11)
    runs = {}
    for build in ("c", "numba"):
        if build == "numba":
            monkeypatch.setenv("ROBUSTCTL_SCALAR", "numba")
        ol = open_loop(**kw)
        assert ol.build == build
        law = np.random.default_rng(4).normal(0.0, 12.0, (50, 4, 4))     # commands that hit both limits
        seen = []
        for k in range(50):
            if k % 7 == 3:
                for i in range(4):                               # one by one
                    seen.append(ol.observe(i).copy())
                    ol.advance(law[k, i], i)
            else:
                seen.append(ol.observe().copy())
                ol.advance(law[k])
        runs[build] = (np.concatenate([np.ravel(a) for a in seen]), ol.x.copy(), ol.v.copy(), ol.u.copy(),
                       ol.status.copy(), ol.t_fail.copy(), ol.steps.copy())
    c, n = runs["c"], runs["numba"]
    assert all(np.array_equal(a, b, equal_nan=True) and a.tobytes() == b.tobytes() for a, b in zip(c, n))
    assert list(c[4]) == [0, 0, 0, rc.Status.DIVERGED] and list(c[6]) == [50, 50, 50, 1]
    assert ((c[3] == -15.0) | (c[3] == 20.0)).any()            # the saturation binds at the end


def _oob_step(t, Ts, y, r, c, z, u, znew):
    k = int(y[0])                                       # an index the size analysis cannot bound
    u[0] = -y[k] - 0.5 * y[1]


@dataclass(frozen=True)
class _OobLaw(rc.Controller):
    nu, ny = 1, 2
    step = staticmethod(_oob_step)


def _quotient_index_step(t, Ts, y, r, c, z, u, znew):
    n = int(1.0 / y[0])                                  # numba raises here where y[0] == 0
    m = min(n + 100000000, 1)                           # 0 or 1 for every finite quotient
    u[0] = -y[m] - 0.5 * y[1]


@dataclass(frozen=True)
class _QuotientIndexLaw(rc.Controller):
    nu, ny = 1, 2
    step = staticmethod(_quotient_index_step)


def test_the_c_build_computes_no_index_from_the_infinity_of_a_division_by_zero(monkeypatch):
    """C runs the call to its end after the zero divisor (numba leaves it there): the quotient is 0 then, not
    inf, so int() of it is no INT64_MIN and y[m] stays inside y; the sample stops RAISED on both builds."""
    from robustctl.engine.footprint import SizeWarning
    from robustctl.plants.double_integrator import DoubleIntegrator
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SizeWarning)
        c, n = _both(monkeypatch, DoubleIntegrator(), _QuotientIndexLaw(), [[0.5, 0.0], [0.0, 0.0], [0.25, 0.1]],
                     t_final=0.5, Ts=0.25)
    _same(c, n)
    assert list(c.status) == [rc.Status.OK, rc.Status.RAISED, rc.Status.OK] and c.t_fail[1] == 0.0


def test_bounds_checks_run_the_numba_build_and_stop_the_sample_that_indexes_past_its_vector(monkeypatch):
    from robustctl.engine.footprint import SizeWarning
    from robustctl.plants.double_integrator import DoubleIntegrator
    args = (DoubleIntegrator(), _OobLaw(), [[0.5, 0.0], [7.0, 0.0], [1.5, -1.0]])
    with pytest.warns(SizeWarning, match="y"):
        plain = rc.simulate(*args, t_final=0.01, Ts=1e-3)
    assert plain.info["build"] == "c" and (plain.status == 0).all()        # C has no bounds checks
    monkeypatch.setenv("ROBUSTCTL_BOUNDSCHECK", "1")
    checked = rc.simulate(*args, t_final=0.01, Ts=1e-3)          # (the size warning is once per combination)
    assert checked.info["build"] == "numba"
    assert list(checked.status) == [rc.Status.OK, rc.Status.RAISED, rc.Status.OK] and checked.t_fail[1] == 0.0
    for name in FIELDS:                                   # the samples that stay in bounds: the same bits
        assert np.array_equal(getattr(checked, name)[[0, 2]], getattr(plain, name)[[0, 2]], equal_nan=True), name


# ---- integers are numba's int64 in the C loop (C's int would wrap beyond 2**31)
def _big_step(t, Ts, y, r, c, z, u, znew):
    m = c.n * 3
    k = int(t * 4.0e9)
    u[0] = -2.0 * y[0] - y[1] + 1e-9 * (m - 9000000000) + 1e-12 * float(abs(k) - max(k, 0))


@dataclass(frozen=True)
class _BigIntLaw(rc.Controller):
    n: int = 3_000_000_000
    nu, ny = 1, 2
    step = staticmethod(_big_step)


def test_integers_beyond_32_bits_give_the_numba_kernels_bits(monkeypatch):
    from robustctl.plants.double_integrator import DoubleIntegrator
    c, n = _both(monkeypatch, DoubleIntegrator(), _BigIntLaw(), [[0.5, 0.0]], t_final=1.0, Ts=1e-2)
    assert c.info["build"] == "c"
    _same(c, n)


# ---- a helper numba compiles with fastmath (or error_model="numpy") has bits (or exceptions) the C loop does not
# reproduce: that combination runs on numba
import numba  # noqa: E402


@numba.njit(fastmath=True)
def _fm_dot(y):
    return 0.3 * y[0] * y[1] + 0.7 * y[0] + 1.1 * y[1] * y[1]


def _fm_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -2.0 * y[0] - y[1] - 0.01 * _fm_dot(y)


@dataclass(frozen=True)
class _FastMathLaw(rc.Controller):
    nu, ny = 1, 2
    step = staticmethod(_fm_step)


def test_a_fastmath_helper_runs_on_the_numba_kernel(monkeypatch):
    from robustctl.plants.double_integrator import DoubleIntegrator
    monkeypatch.delenv("ROBUSTCTL_SCALAR", raising=False)
    res = rc.simulate(DoubleIntegrator(), _FastMathLaw(), [0.5, 0.1], t_final=0.05, Ts=1e-3)
    assert res.info["build"] == "numba"


def test_a_named_compiler_that_does_not_run_warns_and_runs_numba(monkeypatch, tmp_path):
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.state_feedback import StateFeedback
    monkeypatch.setenv("ROBUSTCTL_CC", str(tmp_path / "no-such-cc"))
    monkeypatch.delenv("ROBUSTCTL_SCALAR", raising=False)
    for name in ("_CC", "_BUILT", "_LOADED"):
        monkeypatch.setattr(cloop, name, [] if name == "_CC" else {})
    with pytest.warns(RuntimeWarning, match="ROBUSTCTL_CC=.*does not run.*numba"):
        res = rc.simulate(Pendulum(), StateFeedback(K=[[8.0, 2.5]]), [0.7, 0.0], t_final=0.05, Ts=1e-3)
    assert res.info["build"] == "numba"


# ---- math.floor / math.ceil are int64 in numba: an infinite or NaN argument gives INT64_MIN, not inf or NaN
def _floor_step(t, Ts, y, r, c, z, u, znew):
    big = y[0] * 1e300 * 1e300                     # +inf for y[0] > 0, -inf below, 0 at 0
    u[0] = -2.0 * y[0] - y[1] + 1e-20 * math.floor(big) - 1e-20 * math.ceil(-big) + 0.1 * math.floor(y[1])


@dataclass(frozen=True)
class _FloorLaw(rc.Controller):
    nu, ny = 1, 2
    step = staticmethod(_floor_step)


def test_floor_and_ceil_of_non_finite_values_give_the_numba_kernels_bits(monkeypatch):
    from robustctl.plants.double_integrator import DoubleIntegrator
    c, n = _both(monkeypatch, DoubleIntegrator(), _FloorLaw(), [[0.5, -0.3], [-0.5, 0.2], [0.0, -0.0]],
                 t_final=0.05, Ts=1e-3)
    assert c.info["build"] == "c" and (n.status == 0).all()
    _same(c, n)


# ---- `and` / `or` give an operand's value in Python and numba (C's && and || give 0 or 1)
def _boolop_step(t, Ts, y, r, c, z, u, znew):
    a = y[0] > 0.2 and y[1]
    b = (y[1] > 0.0) or -3.5
    u[0] = -2.0 * y[0] - y[1] + 0.1 * a + 0.01 * b + 0.001 * (y[0] and 2.5) + 0.002 * (y[1] < 0.0 or y[0] > 0.0)


@dataclass(frozen=True)
class _BoolOpLaw(rc.Controller):
    nu, ny = 1, 2
    step = staticmethod(_boolop_step)


def test_and_or_values_give_the_numba_kernels_bits(monkeypatch):
    from robustctl.plants.double_integrator import DoubleIntegrator
    c, n = _both(monkeypatch, DoubleIntegrator(), _BoolOpLaw(), [[0.5, -0.3], [-0.5, 0.2], [0.0, 0.0]],
                 t_final=0.3, Ts=1e-3)
    assert c.info["build"] == "c"
    _same(c, n)


def test_ranges_on_threads_give_the_one_thread_bits(monkeypatch):
    """ctypes calls of the C loop from a thread pool (each range its own work block and zero-division flag)."""
    import importlib
    import numba as nb
    sim = importlib.import_module("robustctl.engine.simulate")
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.smc import SlidingMode
    monkeypatch.delenv("ROBUSTCTL_SCALAR", raising=False)
    plants = [Pendulum(a=1.0 + 0.01 * i) for i in range(24)]
    kw = dict(t_final=0.3, Ts=1e-3, noise=rc.GaussianNoise(std=0.3), sensor=rc.Sensor(noise_std=1e-3, delay=2),
              seed=7, kernel="scalar")
    one = rc.simulate(plants, SlidingMode(s1=3.0, k=4.0), [0.5, 0.0], **kw)
    monkeypatch.setattr(sim, "PARALLEL_MIN_WORK", 1)
    monkeypatch.setattr(nb.config, "NUMBA_NUM_THREADS", 4)
    many = rc.simulate(plants, SlidingMode(s1=3.0, k=4.0), [0.5, 0.0], **kw)
    assert one.info["build"] == many.info["build"] == "c"
    _same(one, many)


# ---- an integer to a real power is a real (numba converts the base): n ** 2.0 / 3 is no integer division
def _ipow_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -2.0 * y[0] - y[1] + 1e-3 * (c.n ** 2.0 / 3) + 1e-12 * (c.m ** 2.0)


@dataclass(frozen=True)
class _IntPowLaw(rc.Controller):
    n: int = 5
    m: int = 3_000_000_000
    nu, ny = 1, 2
    step = staticmethod(_ipow_step)


def test_an_integer_to_a_real_power_is_real(monkeypatch):
    from robustctl.plants.double_integrator import DoubleIntegrator
    c, n = _both(monkeypatch, DoubleIntegrator(), _IntPowLaw(), [[0.5, -0.3]], t_final=0.05, Ts=1e-3)
    assert c.info["build"] == "c"
    _same(c, n)


def test_a_compiler_that_hangs_is_given_up_and_numba_runs(monkeypatch, tmp_path):
    from robustctl.plants.pendulum import Pendulum
    from robustctl.controllers.state_feedback import StateFeedback
    cc = tmp_path / "slowcc"
    cc.write_text('#!/bin/sh\nif [ "$1" = --version ]; then echo slowcc 1.0; exit 0; fi\nexec sleep 30\n')
    cc.chmod(0o755)
    monkeypatch.delenv("ROBUSTCTL_SCALAR", raising=False)
    monkeypatch.setattr(cloop, "COMPILE_TIMEOUT", 1)
    monkeypatch.setattr(cloop, "_CC", [[str(cc)]])
    monkeypatch.setattr(cloop, "_BUILT", {})
    monkeypatch.setattr(cloop, "_LOADED", {})
    res = rc.simulate(Pendulum(), StateFeedback(K=[[8.0, 2.5]]), [0.7, 0.0], t_final=0.05, Ts=1e-3)
    assert res.info["build"] == "numba"


_ZIG_CHILD = textwrap.dedent("""
    import hashlib, json, numpy as np, robustctl as rc
    from robustctl.engine import cloop
    from robustctl.plants.quadrotor import Quadrotor
    from robustctl.controllers.rise_quadrotor import RiseQuadrotor
    from robustctl.references.ramp_sine import quadrotor_trajectory
    plants = [Quadrotor(b=tuple(r)) for r in np.random.default_rng(5).uniform(0.5, 1.0, (40, 4))]
    out = {"cc": cloop.compiler()}
    for kernel in ("scalar", "blocked"):
        r = rc.simulate(plants, RiseQuadrotor(), [0, .1, .1, .1, 0, 0, 0, 0], t_final=0.3, Ts=1e-3,
                        reference=quadrotor_trajectory(), record_every=10, seed=3, kernel=kernel,
                        noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5)), sensor=rc.Sensor(noise_std=1e-3, delay=1))
        h = hashlib.sha256(b"".join(np.ascontiguousarray(getattr(r, f)).tobytes()
                                    for f in ("x", "u", "v", "z", "u_peak", "status", "t_fail")))
        out[kernel] = [r.info["build"], h.hexdigest()]
    print(json.dumps(out))
""")


def test_without_a_system_compiler_the_ziglang_package_builds_both_kernels_with_the_same_bits(tmp_path):
    """A machine with no C compiler on PATH and the ``ziglang`` package installed (``pip install ziglang``):
    robustctl picks ``zig cc`` (clang) by itself, and the scalar and the blocked kernel's C builds it makes give
    the bits of the system compiler's builds (noise, sensor noise and a delay in use). Each in a child process
    with its own cache; the zig child sees a PATH with nothing on it."""
    pytest.importorskip("ziglang")
    import json
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        pytest.skip("no system C compiler to compare with")
    runs = {}
    for name, path in (("zig", str(tmp_path / "empty-bin")), ("system", os.environ.get("PATH", ""))):
        env = {k: v for k, v in os.environ.items() if k not in ("ROBUSTCTL_CC", "ROBUSTCTL_SCALAR", "ROBUSTCTL_BLOCKED")}
        env.update(PATH=path, ROBUSTCTL_CACHE_DIR=str(tmp_path / name))
        r = subprocess.run([sys.executable, "-c", _ZIG_CHILD], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr[-3000:]
        runs[name] = json.loads(r.stdout.strip().splitlines()[-1])
    assert runs["zig"]["cc"][-3:] == ["-m", "ziglang", "cc"] and "ziglang" not in " ".join(runs["system"]["cc"])
    for kernel in ("scalar", "blocked"):
        assert runs["zig"][kernel][0] == runs["system"][kernel][0] == "c"
        assert runs["zig"][kernel][1] == runs["system"][kernel][1], kernel


# ---- the cache key, the names a body reads, the source it is translated from
def test_the_cache_key_holds_the_whole_compiler_command(monkeypatch, tmp_path):
    """``ROBUSTCTL_CC="cc -ffast-math"`` prints the plain compiler's version line: its kernels must not be the
    plain compiler's (a fast-math build reports a NaN sample as OK). Probed with a harmless option: loading a
    fast-math library here would set the process's flush-to-zero mode for every later test."""
    monkeypatch.setenv("ROBUSTCTL_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(cloop, "_LOADED", {})
    text = "double rc_probe(double x) { return x != x ? 1.0 : 0.0; }\n"
    base = cloop.compiler()
    folders = []
    for cmd in (base, base + ["-DRC_KEY_PROBE=1"]):
        monkeypatch.setattr(cloop, "_CC", [cmd])
        folders.append(cloop.load(text, "probe", wrap=lambda lib, folder, key: folder))
    assert folders[0] != folders[1] and all(f.is_dir() for f in folders)
    monkeypatch.setattr(cloop, "_CC", [base])
    assert cloop.load(text, "probe", wrap=lambda lib, folder, key: folder) == folders[0]


def test_extra_files_may_not_take_the_cache_folders_own_names_and_sil_refuses_the_name_kernel():
    from robustctl.codegen.sil import sil
    from robustctl.controllers.state_feedback import StateFeedback
    with pytest.raises(ValueError, match="kernel.c"):
        cloop.load("int rc_x;\n", "probe", {"kernel.c": "int y;\n"})
    with pytest.raises(rc.ParameterError, match="`name` = 'kernel'"):
        sil(StateFeedback(K=[[1.0, 2.0]]), name="kernel")


G = 5.0                                  # a module global that the closure's cell of the same name hides


def _closure_deriv(G):
    def deriv(t, x, u, d, p, dx):
        dx[0] = x[1]
        dx[1] = G * u[0] - p.k * x[0]
    return deriv


@dataclass(frozen=True)
class _ClosurePlant(rc.Plant):
    k: float = 0.5
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(_closure_deriv(1.5))


def test_a_closure_cell_is_read_before_the_module_global_of_its_name(monkeypatch):
    """The function reads its cell G = 1.5, not the module global G = 5: the C build gives numba's value."""
    from robustctl.controllers.state_feedback import StateFeedback
    c, n = _both(monkeypatch, _ClosurePlant(), StateFeedback(K=[[1.0, 2.0]]), [[1.0, 0.0]], t_final=0.2, Ts=1e-3)
    assert c.info["build"] == "c" and n.info["build"] == "numba"
    _same(c, n)
    g5 = rc.simulate(_ClosurePlant(), StateFeedback(K=[[1.0, 2.0]]), [[1.0, 0.0]], t_final=0.2, Ts=1e-3,
                     kernel="scalar")
    assert np.array_equal(g5.x, c.x)
    # the answer of G = 1.5, not of G = 5: the law u = -(a + 2 b) against dx1 = G u - 0.5 a
    assert abs(c.x[0, -1, 1] - n.x[0, -1, 1]) == 0 and c.x[0, -1, 1] > -0.6


def _negidx_deriv(t, x, u, d, p, dx):
    for j in range(2):
        dx[j - 1] = -p.k * x[j] + (u[0] if j == 0 else 0.0)       # dx[-1], then dx[0]: Python wraps -1


@dataclass(frozen=True)
class _NegIdx(rc.Plant):
    k: float = 0.7
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(_negidx_deriv)


def test_a_computed_negative_index_counts_from_the_end_on_the_c_build(monkeypatch):
    """``dx[j - 1]`` at j = 0 is dx[1] in Python and numba, and in the C build (not dx[-1], outside the vector)."""
    from robustctl.controllers.state_feedback import StateFeedback
    c, n = _both(monkeypatch, _NegIdx(), StateFeedback(K=[[1.0, 2.0]]), [[0.5, 1.0]], t_final=0.3, Ts=1e-3)
    assert c.info["build"] == "c"
    _same(c, n)
    # dx = [-k b, -k a + u]: b decays at rate k from 1.0
    assert abs(c.x[0, -1, 1] - 1.0) > 0.05


_MODULE_V1 = '''
from dataclasses import dataclass
import robustctl as rc

def deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = 1.0 * u[0] + 0.0

@dataclass(frozen=True)
class P(rc.Plant):
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(deriv)
'''


@pytest.mark.parametrize("edit", ["body", "above", "constant"])
def test_a_file_edited_after_import_is_not_translated(tmp_path, monkeypatch, edit):
    """The user saves an edit without importing again: the process runs the code it loaded (numba compiles
    that bytecode), never a translation of the new text, nor of another function now at the old lines."""
    import importlib
    from robustctl.controllers.state_feedback import StateFeedback
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in (f"_rc_edited_{edit}", f"_rc_unedited_{edit}"):
        (tmp_path / f"{name}.py").write_text(_MODULE_V1)
    importlib.invalidate_caches()
    mod = importlib.import_module(f"_rc_edited_{edit}")
    ref = importlib.import_module(f"_rc_unedited_{edit}")
    if edit == "body":
        new = _MODULE_V1.replace("1.0 * u[0]", "50.0 * u[0]")
    elif edit == "constant":                     # only a constant changes: 0.0 to -0.0 (equal as numbers)
        new = _MODULE_V1.replace("u[0] + 0.0", "u[0] + -0.0")
    else:                                        # a function inserted above: the old lines now hold it
        new = _MODULE_V1.replace("def deriv(", "def deriv_fast(t, x, u, d, p, dx):\n    dx[0] = x[1]\n"
                                 "    dx[1] = 50.0 * u[0]\n\ndef deriv(", 1)
    (tmp_path / f"_rc_edited_{edit}.py").write_text(new)
    kw = dict(t_final=0.2, Ts=1e-3)
    law = StateFeedback(K=[[1.0, 2.0]])
    from robustctl.engine.kernels import BlockedFallback
    for kernel in ("scalar", "blocked"):
        want = rc.simulate(ref.P(), law, [[1.0, 0.0]], kernel=kernel, **kw)
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            got = rc.simulate(mod.P(), law, [[1.0, 0.0]], kernel=kernel, **kw)
        assert want.info["build"] == "c" and got.info["build"] == "numba", kernel
        if kernel == "blocked":                  # the lane transform refuses it too, naming the fix
            assert any(issubclass(w.category, BlockedFallback) and "import the module" in str(w.message)
                       for w in seen)
        np.testing.assert_allclose(got.x, want.x, rtol=1e-12, atol=1e-15)
    assert abs(want.x[0, -1, 1]) > 0.1                  # the gain acts: 50 would give another state


def _literal_pow_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -y[0] + (3 ** 25) * 1e-15 + (2 ** 40) * 1e-15


@dataclass(frozen=True)
class _LiteralPowLaw(rc.Controller):
    step = staticmethod(_literal_pow_step)
    nu, ny = 1, 2


def test_an_integer_power_of_a_literal_is_computed_in_64_bits(monkeypatch):
    """``3 ** 25`` and ``2 ** 40`` are computed in 64 bits, as numba does (C int arithmetic overflows there)."""
    from robustctl.plants.double_integrator import DoubleIntegrator
    c, n = _both(monkeypatch, DoubleIntegrator(), _LiteralPowLaw(), [[0.3, 0.0]], t_final=0.05, Ts=1e-3)
    assert c.info["build"] == "c"
    _same(c, n)


@pytest.mark.parametrize("build", ["c", "numba"])
def test_the_step_api_refuses_a_sample_index_outside_the_batch(monkeypatch, build):
    """observe(2) of 2 samples would write past the arrays (the process aborts at exit), observe(-1) read
    elsewhere: both are refused, on both builds, and an index inside the batch still works."""
    from robustctl.controllers.state_feedback import StateFeedback
    from robustctl.engine.stepping import open_loop
    from robustctl.plants.double_integrator import DoubleIntegrator
    if build == "numba":
        monkeypatch.setenv("ROBUSTCTL_SCALAR", "numba")
    ol = open_loop(plant=DoubleIntegrator(), controller=StateFeedback(K=[[1.0, 2.0]]), x0=[[1.0, 0.0], [0.5, 0.5]],
                   t_final=0.1, Ts=1e-2)
    for bad in (2, -1, True, 1.0):
        with pytest.raises(rc.ParameterError, match=r"`i` = .*not a sample of this batch"):
            ol.observe(bad)
        with pytest.raises(rc.ParameterError, match=r"`i`"):
            ol.advance([0.0], bad)
        with pytest.raises(rc.ParameterError, match=r"`i`"):
            ol.reset(bad)
    y1 = ol.observe(1)
    ol.advance([0.0], 1)
    assert y1.shape == (2,) and list(ol.steps) == [0, 1]


def test_a_compiler_command_with_fast_math_builds_nothing_and_says_why(monkeypatch):
    """A fast-math kernel reports a NaN sample as OK, and its library sets flush-to-zero for the whole process:
    ``ROBUSTCTL_CC="cc -ffast-math"`` warns, naming the option, and the numba build runs."""
    from robustctl.controllers.state_feedback import StateFeedback
    from robustctl.plants.pendulum import Pendulum
    base = cloop.compiler()
    monkeypatch.setenv("ROBUSTCTL_CC", " ".join(base + ["-ffast-math"]))
    monkeypatch.delenv("ROBUSTCTL_SCALAR", raising=False)
    for name in ("_CC", "_BUILT", "_LOADED"):
        monkeypatch.setattr(cloop, name, [] if name == "_CC" else {})
    with pytest.warns(RuntimeWarning, match=r"-ffast-math changes the IEEE arithmetic.*numba build"):
        res = rc.simulate(Pendulum(), StateFeedback(K=[[8.0, 2.5]]), [0.7, 0.0], t_final=0.05, Ts=1e-3)
    assert res.info["build"] == "numba"
