"""The blocked kernel's C build (engine/cblocked.py): the generated module translated to C gives the numba
build's bits in every phase, reruns a flagged block with the safe forms, writes every real multiply-add
as one fused operation in both builds, and runs where no compiler is found on numba."""
import math
from dataclasses import dataclass, make_dataclass

import numba
import numpy as np
import pytest

import robustctl as rc
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.controllers.smc_quadrotor import SmcQuadrotor
from robustctl.controllers.state_feedback import StateFeedback
from robustctl.engine import cblocked, cloop
from robustctl.engine.blocked import BLOCK
from robustctl.plants.quadrotor import Quadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory

from builds import both, same  # noqa: E402 (tests/builds.py)
from test_blocked import FarCos, Runaway  # noqa: E402 (plants whose cos leaves the range, whose cosh overflows)

pytestmark = pytest.mark.skipif(cloop.compiler() is None, reason="no C compiler")

X0_Q = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
def _both(monkeypatch, *args, **kw):
    """(C build, numba build) of the same blocked run, each on the blocked kernel."""
    c, n = both(monkeypatch, "blocked", *args, **kw)
    assert c.info["kernel"] == n.info["kernel"] == "blocked"
    assert c.info["build"] == "c" and n.info["build"] == "numba"
    return c, n


_same = same


def test_c_build_gives_the_numba_builds_bits_with_every_phase_in_use(monkeypatch):
    """Two blocks (the second part-filled), per-sample plants, Gaussian disturbance held over 3 periods, sensor
    noise and a 2-period delay, saturation and a rate limit that bind, 3 substeps of a 3-stage tableau, a
    sample that diverges, one at 6 rad (its block leaves the small forms of cos)."""
    n = BLOCK + 9
    plants = [Quadrotor(b=(0.8 - 0.005 * i, 0.5 + 0.004 * i, 0.7, 0.6)) for i in range(n)]
    x0 = np.array([X0_Q] * n)
    x0[3, 1] = 50.0                                            # diverges at once
    x0[BLOCK + 2, 3] = 6.0                                     # beyond +-3 rad: the full forms
    kw = dict(t_final=0.4, Ts=2e-3, reference=quadrotor_trajectory(), substeps=3, method="rk3",
              noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5), every=3), sensor=rc.Sensor(noise_std=1e-3, delay=2),
              limits=rc.Limits(umin=-60.0, umax=90.0, rate=(1e3, 1.0, 1.0, 1.0)),
              divergence_limit=40.0, seed=11)
    c, nb = _both(monkeypatch, plants, RiseQuadrotor(k1=(2.0, 6.0, 3.0, 3.0)), x0, **kw)
    assert c.status[3] != 0 and (np.delete(c.status, 3) == 0).all()
    assert (np.abs(c.u) >= 89.9).any()                                            # saturation binds
    steps = np.abs(np.diff(np.delete(c.u, 3, axis=0)[:, 1:], axis=1))            # after the first period
    assert np.nanmax(steps[..., 1:]) <= 1.0 * 2e-3 + 1e-15                        # the rate limit holds ...
    assert (steps[..., 1:] >= 1.0 * 2e-3 - 1e-15).any()                           # ... and binds
    _same(c, nb)


PHASE = 4.0 * math.pi / 3.0                 # 4.19 rad, beyond the small forms' 3 rad
OMEGA = 4000.0                              # rad/s: OMEGA * Ts = 4 rad at 1 ms


def _sin_of(a):
    return math.sin(a)


def const_trig_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = -x[0] + (math.cos(4.0) + _sin_of(PHASE) * math.cos(-math.pi)) * u[0] + p.k * math.sin(x[0])


@dataclass(frozen=True)
class ConstTrig(rc.Plant):
    """Cosines and sines of constants beyond 3 rad (a literal, a module global through a helper, -math.pi)
    beside one of the state."""

    k: float = 0.3
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(const_trig_deriv)


def ts_trig_step(t, Ts, y, r, c, z, u, znew):
    w = OMEGA * Ts
    u[0] = -c.k * (y[0] * math.cos(OMEGA * Ts) + y[1] * math.sin(w) * math.cos(c.phase)) + math.cos(y[0])


@dataclass(frozen=True)
class TsTrig(rc.Controller):
    """A law whose cosines and sines of the period and of a parameter (beyond 3 rad) are the same every period."""

    k: float = 1.0
    phase: float = 3.5
    step = staticmethod(ts_trig_step)
    nu, ny = 1, 2


def test_trig_of_run_constants_beyond_three_radians_is_right_on_both_builds(monkeypatch):
    """numba folds a call of a constant when it compiles, and computes a call of the period or a parameter once
    before the time loop: in the small form, before the flag it raises beyond 3 rad can be read (that build gave
    NaN and `nonfinite`). The lane transform gives such calls the safe form, whose range test is a branch. Both
    builds then give the same bits, within rounding of the scalar kernel."""
    x0 = np.array([[1.0, 0.0], [0.5, 0.2], [0.0, 1.0]])
    kw = dict(t_final=0.5, Ts=1e-3)
    for law in (StateFeedback(K=[[1.0, 2.0]]), TsTrig()):
        c, n = _both(monkeypatch, ConstTrig(), law, x0, **kw)
        _same(c, n)
        s = rc.simulate(ConstTrig(), law, x0, kernel="scalar", **kw)
        assert (c.status == 0).all() and (s.status == 0).all()
        np.testing.assert_allclose(c.x, s.x, rtol=1e-12, atol=1e-14)


def test_a_sign_law_and_measurement_noise_alone_give_the_numba_bits(monkeypatch):
    """A law that switches on the sign of its surface, sensor noise without delay, RK4, the default limits."""
    plants = [Quadrotor(b=(0.6 + 0.01 * i, 0.5, 0.7, 0.6)) for i in range(BLOCK)]
    kw = dict(t_final=0.5, Ts=1e-3, reference=quadrotor_trajectory(), sensor=rc.Sensor(noise_std=1e-2), seed=4,
              record_every=5)
    _same(*_both(monkeypatch, plants, SmcQuadrotor(), X0_Q, **kw))


def test_a_flagged_block_reruns_on_the_c_build_with_the_numba_bits(monkeypatch):
    """A cosine argument beyond the reduction range in block 1 of 3: that block reruns with the safe forms
    (the C library's cosine there) in both builds; every bit and the rerun count agree."""
    ws = [1.0] * BLOCK + [1.0] * 10 + [1e7] + [1.0] * (BLOCK - 11) + [1.0] * 20
    x0 = np.tile([[0.3, 0.0]], (len(ws), 1))
    kw = dict(t_final=0.05, Ts=1e-3, seed=1, noise=rc.GaussianNoise(std=(0.0, 0.2)))
    c, n = _both(monkeypatch, [FarCos(w=w) for w in ws], StateFeedback(K=[[1.0, 2.0]]), x0, **kw)
    assert c.info["reruns"] == {"safe": 1} and np.isfinite(c.x).all()
    _same(c, n)


def test_ranges_of_blocks_on_threads_give_the_one_thread_bits(monkeypatch):
    """ctypes calls of the C build from a thread pool, one block each, against one call for the batch."""
    import importlib
    sim = importlib.import_module("robustctl.engine.simulate")
    plants = [Quadrotor(b=(0.3 + 0.01 * i, 0.5, 0.7, 0.6)) for i in range(3 * BLOCK + 5)]
    kw = dict(t_final=0.3, Ts=1e-3, reference=quadrotor_trajectory(), noise=rc.GaussianNoise(std=0.5), seed=8,
              kernel="blocked")
    monkeypatch.setattr(sim, "PARALLEL_MIN_WORK", 10**12)
    one = rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw)
    monkeypatch.setattr(sim, "PARALLEL_MIN_WORK", 1)
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 3)
    many = rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw)
    assert one.info["build"] == many.info["build"] == "c"
    _same(one, many)


@pytest.mark.parametrize("n", [1, 40, 300])
def test_sample_zero_keeps_its_bits_at_every_batch_size(n):
    kw = dict(t_final=0.2, Ts=1e-3, reference=quadrotor_trajectory(), noise=rc.GaussianNoise(std=0.5),
              kernel="blocked")
    plants = [Quadrotor(b=(0.8 - 0.001 * i, 0.5, 0.7, 0.6)) for i in range(n)]
    seeds = np.arange(100, 100 + n)
    got = rc.simulate(plants, RiseQuadrotor(), X0_Q, seeds=seeds, **kw)
    alone = rc.simulate(plants[0], RiseQuadrotor(), X0_Q, seeds=seeds[:1], **kw)
    assert got.info["build"] == "c"
    assert np.array_equal(got.x[0], alone.x[0]) and np.array_equal(got.u[0], alone.u[0])


def test_no_compiler_runs_the_numba_build_with_the_same_bits(monkeypatch):
    plants = [Quadrotor(b=(0.7, 0.5, 0.7, 0.6))] * 3
    kw = dict(t_final=0.2, Ts=1e-3, reference=quadrotor_trajectory(), noise=rc.GaussianNoise(std=0.5), seed=2,
              kernel="blocked")
    c = rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw)
    monkeypatch.setenv("ROBUSTCTL_CC", "none")
    monkeypatch.setattr(cloop, "_CC", [])
    monkeypatch.setattr(cblocked, "_BUILT", {})
    n = rc.simulate(plants, RiseQuadrotor(), X0_Q, **kw)
    assert c.info["build"] == "c" and n.info["build"] == "numba"
    _same(c, n)


# -- the fused multiply-adds (cblocked.fuse) --

def mixed_deriv(t, x, u, d, p, dx):
    for j in range(2):
        dx[2 * j + 1 - j] = x[j + 1] * p.k - x[2 * j] * p.c     # an index 2 j + 1 - j: integers
    dx[0] = p.k * x[1] + u[0] - 3 * x[0]                       # 3 * x[0]: an integer times a real


@dataclass(frozen=True)
class Mixed(rc.Plant):
    """Real multiply-adds beside integer index arithmetic: only the reals fuse."""

    k: float = 0.7
    c: float = 0.3
    state_names = ("a", "b", "c")
    input_names = ("u",)
    deriv = staticmethod(mixed_deriv)


def test_real_multiply_adds_are_written_fused_and_give_the_same_bits(monkeypatch):
    import importlib
    sim = importlib.import_module("robustctl.engine.simulate")
    law = StateFeedback(K=[[1.0, 0.5, 0.25]])
    x0 = np.array([[0.3, -0.2, 0.1]] * 5) * np.arange(1, 6)[:, None]
    c, n = _both(monkeypatch, [Mixed(k=0.7 + 0.1 * i) for i in range(5)], law, x0, t_final=0.3, Ts=1e-3)
    _same(c, n)
    memo = [k for k, v in sim._BLOCKED.items() if isinstance(v, tuple) and k[0] is Mixed][0]
    text = sim._BLOCKED[memo][3]("fast")[0]
    deriv = text[text.index("def lane_plant_deriv"):text.index("\n\n", text.index("def lane_plant_deriv"))]
    assert "_fma(" in deriv and "_fma(" not in "".join(line.split("] = ", 1)[0] for line in deriv.splitlines())
    assert "* 32 + _rc_j] = _fma(" in deriv or "+ _rc_j] = _fma(" in deriv
    # the record stores of the loop and its index arithmetic are never fused
    loop = text[text.index("def run_blocks"):]
    assert "out.x[i, rec," in loop and "_fma(" not in loop.split("out.x[i, rec,")[1].split("\n")[0]


def test_fuse_leaves_integers_and_comments_alone():
    text = '''
# a comment that stays
def lane_plant_deriv(t, x, u, d, dx, _rc_F_p, _rc_I_p, _rc_R_p, _rc_j):
    k = 2 * _rc_j + 1                       # integers: not fused
    dx[0 * 32 + _rc_j] = x[32 + _rc_j] * _rc_F_p[_rc_j] + u[_rc_j]
    dx[32 + _rc_j] = u[_rc_j] - _rc_F_p[_rc_j] * x[_rc_j] + float(k) * 0.0
    dx[32 + _rc_j] += t * x[_rc_j]
    dx[_rc_j] = (x[_rc_j] * t + u[_rc_j]) if t > 0.0 else u[_rc_j]   # a ternary's body, before its test

def run_blocks(tab, X0, seeds, cfg, rtab, out, check, flagged, b0, b1):
    S = _zeros64(512, _F64)
    Si = _zeros64(32, _I64)
    x = S[0:64]
    u = S[64:96]
    dx = S[96:160]
    Fp = S[160:192]
    Rp = S[192:224]
    Ip = Si[0:32]
    for l in range(32):
        lane_plant_deriv(cfg.t0, x, u, u, dx, Fp, Ip, Rp, l)
'''
    out = cblocked.fuse(text, {})
    assert "# a comment that stays" in out and "# integers: not fused" in out
    assert "k = 2 * _rc_j + 1" in out
    assert "dx[0 * 32 + _rc_j] = _fma(x[32 + _rc_j], _rc_F_p[_rc_j], u[_rc_j])" in out
    assert "_fma(-(_rc_F_p[_rc_j]), x[_rc_j], u[_rc_j])" in out          # c - a * b
    assert "dx[32 + _rc_j] = _fma(t, x[_rc_j], dx[32 + _rc_j])" in out     # x += a * b
    assert "dx[_rc_j] = (_fma(x[_rc_j], t, u[_rc_j])) if t > 0.0 else u[_rc_j]" in out
    c = cblocked.source(out, {}, {"nx": 2, "nu": 1, "nz": 0, "nr": 0, "nd": 1})
    assert "fma(" in c and "#pragma omp simd" in c


def test_a_components_own_overflow_reruns_no_block_in_either_build(monkeypatch):
    x0 = np.tile([[1.0, 0.0]], (BLOCK + 3, 1)) * np.linspace(0.5, 1.5, BLOCK + 3)[:, None]
    c, n = _both(monkeypatch, [Runaway(w=1e3)] * (BLOCK + 3), StateFeedback(K=[[1.0, 2.0]]), x0, t_final=0.05, Ts=1e-3,
                 noise=rc.GaussianNoise(std=(0.0, 0.1)), seed=3)
    assert c.info["reruns"] == {} and np.isfinite(c.x).all()
    _same(c, n)


_SCRIPT = '''
import json, sys
import numpy as np
import robustctl as rc
from robustctl.plants.quadrotor import Quadrotor
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory
res = rc.simulate([Quadrotor(b=(0.8, 0.5, 0.7, 0.6))] * 3, RiseQuadrotor(k1=(float(sys.argv[1]), 6.0, 3.0, 3.0)),
                  [0, .1, .1, .1, 0, 0, 0, 0], t_final=0.1, Ts=1e-3, reference=quadrotor_trajectory(), kernel="blocked",
                  noise=rc.GaussianNoise(std=0.3), seed=1)
print(json.dumps({"build": res.info["build"], "x": res.x[:, -1].tolist()}))
'''


def test_a_second_process_loads_the_c_build_compiling_nothing(tmp_path):
    """The generated C is the same text in every process (its cache key): a second process finds the build."""
    import json
    import os
    import subprocess
    import sys
    script = tmp_path / "user.py"
    script.write_text(_SCRIPT)
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("ROBUSTCTL_BLOCKED", None)

    def run():
        out = subprocess.run([sys.executable, str(script), "1.0"], env=env, capture_output=True, text=True,
                             check=True).stdout
        kernels = tmp_path / "cache" / "kernels"
        folders = {p.name: (p / "kernel.so").stat().st_mtime_ns for p in kernels.iterdir()
                   if p.name.startswith("cblocked-")}
        return json.loads(out.splitlines()[-1]), folders

    a, f1 = run()
    b, f2 = run()
    assert a["build"] == "c" and a == b
    assert len(f1) == 1 and f1 == f2                  # the same folder, its library not compiled again


def test_a_named_compiler_that_does_not_run_warns_and_the_blocked_kernel_runs_numba(monkeypatch, tmp_path):
    kw = dict(t_final=0.1, Ts=1e-3, reference=quadrotor_trajectory(), noise=rc.GaussianNoise(std=0.5), seed=6,
              kernel="blocked")
    c = rc.simulate([Quadrotor()] * 2, RiseQuadrotor(), X0_Q, **kw)
    monkeypatch.setenv("ROBUSTCTL_CC", str(tmp_path / "no-such-cc"))
    for name in ("_CC", "_BUILT", "_LOADED"):
        monkeypatch.setattr(cloop, name, [] if name == "_CC" else {})
    monkeypatch.setattr(cblocked, "_BUILT", {})
    with pytest.warns(RuntimeWarning, match="ROBUSTCTL_CC=.*does not run.*the blocked kernel runs its numba build"):
        n = rc.simulate([Quadrotor()] * 2, RiseQuadrotor(), X0_Q, **kw)
    assert c.info["build"] == "c" and n.info["build"] == "numba"
    _same(c, n)


# -- Python's meaning where C's differs (found by a red-team pass over the C build) --

def loopvar_deriv(t, x, u, d, p, dx):
    s = 0.0
    for i in range(20):                      # too long to be written out: the name read after the loop
        s = s + 0.01 * x[0]
    for k in range(p.n):
        s += x[0]
        k = k + 1                            # assigning the name does not change the iterations
    m = 5
    for m in range(p.n, p.n):                # an empty range leaves the name as it was
        s += 1.0
    for q in range(32):                      # a value carried from one iteration to the next
        s = s * 0.5 + x[1]
    dx[0] = x[-1]                            # counted from the end
    dx[-1] = -x[-2] + u[0] - 0.01 * s + 0.001 * i + 0.001 * m + 0.001 * k + 1e-3 * (7 // p.z) + 0.0 * math.nan
    j = p.n - 3                              # a run-time negative index
    dx[1] = dx[1] + 0.01 * x[j]


def chain_deriv(t, x, u, d, p, dx):
    d1 = 0
    d2 = 0
    d3 = 0
    d4 = 0
    for k in range(p.n):                     # a float reaching d4 through three integer names
        d4 = d3
        d3 = d2
        d2 = d1
        d1 = 0.5 + x[0]
    dx[0] = x[1]
    dx[1] = -x[0] + u[0] + 0.1 * d4


@dataclass(frozen=True)
class PythonLoops(rc.Plant):
    n: int = 4
    z: int = 0                               # 7 // 0: 0 under numba's error model, no crash in C
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(loopvar_deriv)


@dataclass(frozen=True)
class Chain(rc.Plant):
    n: int = 6
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(chain_deriv)


def iarr_init(t, y, r, c, z):
    w = np.zeros(2, np.int64)                # an integer array: y ** w[0] is exponentiation by squaring
    w[0] = 3
    w[1] = c.n
    z[0] = y[0] ** w[0] + 0.1 * w[1]


def iarr_step(t, Ts, y, r, c, z, u, znew):
    znew[0] = z[0]
    u[0] = -y[0] - 2.0 * y[1] + 0.01 * z[0]


@dataclass(frozen=True)
class IntArrayLaw(rc.Controller):
    n: int = 2
    nu, ny, nz = 1, 2, 1
    init = staticmethod(iarr_init)
    step = staticmethod(iarr_step)


@pytest.mark.parametrize("plant, law", [(PythonLoops(), StateFeedback(K=[[1.0, 2.0]])),
                                        (Chain(), StateFeedback(K=[[1.0, 2.0]])),
                                        (Chain(), IntArrayLaw())])
def test_python_semantics_the_c_build_must_keep(monkeypatch, plant, law):
    """A loop's name after the loop (last value; unchanged by an empty range; the body's assignments do not
    change the iterations), a value carried through 32 iterations of a component's loop, negative indices
    (literal and run-time), integer floor division by zero, a float reaching a name through a chain of
    integer ones, an int64 array: the C build gives the numba build's bits."""
    x0 = np.array([[0.3, -0.2]] * 33) * np.linspace(-2, 2, 33)[:, None] + 0.01
    c, n = _both(monkeypatch, [plant] * 33, law, x0, t_final=0.05, Ts=1e-3)
    _same(c, n)


def heap_init(t, y, r, c, z):
    w = np.zeros(c.n)                        # a run-time size in a lane function: the numba build runs it
    w[0] = y[0]
    z[0] = w[0]


@dataclass(frozen=True)
class HeapLaw(rc.Controller):
    n: int = 3
    nu, ny, nz = 1, 2, 1
    init = staticmethod(heap_init)
    step = staticmethod(iarr_step)


def test_what_the_translator_refuses_runs_on_numba_without_a_compiler_error(monkeypatch):
    monkeypatch.delenv("ROBUSTCTL_BLOCKED", raising=False)
    res = rc.simulate([Chain()] * 3, HeapLaw(), [0.3, 0.0], t_final=0.02, Ts=1e-3, kernel="blocked")
    assert res.info["kernel"] == "blocked" and res.info["build"] == "numba"
    with pytest.raises(cblocked.Untranslatable, match="run-time size in a lane function"):
        import importlib
        sim = importlib.import_module("robustctl.engine.simulate")
        memo = [k for k, v in sim._BLOCKED.items() if isinstance(v, tuple) and k[1] is HeapLaw][0]
        text, glob = sim._BLOCKED[memo][3]("fast")
        cblocked.source(text, glob, {"nx": 2, "nu": 1, "nz": 1, "nr": 0, "nd": 0})


# ---------------------------------------------------------------- a substep's private buffers
def _private(monkeypatch, plant, law, x0, **kw):
    """The block buffers the C build keeps in a lane loop's locals for this combination, and the two builds'
    results."""
    import importlib
    sim = importlib.import_module("robustctl.engine.simulate")
    c, n = _both(monkeypatch, [plant] * 33, law, x0, t_final=0.06, Ts=1e-3, **kw)
    memo = [k for k, v in sim._BLOCKED.items() if isinstance(v, tuple) and k[0] is type(plant)
            and k[1] is type(law) and (kw.get("disturbance") is None or k[3] is type(kw["disturbance"]))]
    text, glob = sim._BLOCKED[memo[-1]][3]("fast")
    return set(cblocked._module_of(text, glob).private_rows), c, n


def test_a_substeps_stages_state_and_disturbance_live_in_the_lane_loop():
    """The Chapter 4 loop: a substep's stage state, RK stages and disturbance rows are private to its lane
    loops; the state, the saved state and everything read across periods stay in the block."""
    import importlib
    sim = importlib.import_module("robustctl.engine.simulate")
    rc.simulate([Quadrotor(b=(0.8, 0.5, 0.7, 0.6))] * 2, RiseQuadrotor(), X0_Q, t_final=0.01, Ts=1e-3,
                reference=quadrotor_trajectory(), kernel="blocked")
    texts = [v[3]("fast") for k, v in sim._BLOCKED.items() if k[0] is Quadrotor and k[1] is RiseQuadrotor
             and isinstance(v, tuple) and "K3 = S[" in v[3]("fast")[0]]      # RK4 (another test may run rk3)
    text, glob = texts[-1]
    mod = cblocked._module_of(text, glob)
    assert {"xs", "d", "dd", "K0", "K1", "K2", "K3"} <= set(mod.private_rows)
    kept = {"x", "xk", "y", "z", "znew", "u", "ulim", "uprev", "v", "peak", "dn", "Fp", "Fc"}
    assert not kept & set(mod.private_rows)
    assert mod.private_rows["K0"] == 8 and mod.private_rows["dd"] == 4
    c = cblocked.source(text, glob, {"nx": 8, "nu": 4, "nz": 12, "nr": 12, "nd": 4})
    assert c.count("double K0[8];") == 2 and "#pragma GCC ivdep" in c        # the small and the full substep


def _plant(name, deriv):
    """A two-state plant (a, b; two disturbance channels), input u, parameter w = 2, derivative ``deriv``."""
    return make_dataclass(name, [("w", float, 2.0)], bases=(rc.Plant,), frozen=True,
                          namespace={"__module__": __name__, "state_names": ("a", "b"), "input_names": ("u",),
                                     "deriv": staticmethod(deriv)})


def _disturbance(name, dist):
    """A two-channel disturbance with parameter a = 0.3 evaluated by ``dist``."""
    return make_dataclass(name, [("a", float, 0.3)], bases=(rc.Disturbance,), frozen=True,
                          namespace={"__module__": __name__, "nd": 2, "dist": staticmethod(dist)})


def rows_first_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = -p.w * x[0] + u[0] + d[0] + 0.25 * dx[0]      # a row it wrote: still private


def stale_deriv(t, x, u, d, p, dx):
    dx[1] = -p.w * x[0] + u[0] + d[0] + 0.25 * dx[0]      # the row from the stage's last substep: in the block
    dx[0] = x[1]


def loopvar_rows_deriv(t, x, u, d, p, dx):
    for k in range(2):
        k = 1                                 # the body rebinds the loop's name: only dx[1] is written
        dx[k] = -p.w * x[0] + u[0]
    dx[0] = x[1] + 0.25 * dx[0]              # dx[0] read before anything wrote it


def _write0(dx, v):
    dx[0] = v
    return 1.0


def branch_call_deriv(t, x, u, d, p, dx):
    dx[1] = -p.w * x[0] + u[0]
    q = _write0(dx, x[1]) if t < 0.01 else 0.0   # dx[0] written in one branch of an expression only
    dx[1] = dx[1] + 0.25 * dx[0] + 0.0 * q


def sometimes_dist(t, x, p, out):
    out[0] = p.a * x[0]
    if t < 0.02:                              # afterwards out[1] keeps its last value: the block's row
        out[1] = p.a + t


def early_dist(t, x, p, out):
    out[0] = p.a * x[0]
    if t > 0.03:                              # an early return: out[1] written first only sometimes
        return
    out[1] = p.a - t


def two_d_deriv(t, x, u, d, p, dx):
    dx[0] = x[1] + d[1]
    dx[1] = -p.w * x[0] + u[0] + d[0]


RowsFirst, Stale = _plant("RowsFirst", rows_first_deriv), _plant("Stale", stale_deriv)
LoopVarRows, BranchCall = _plant("LoopVarRows", loopvar_rows_deriv), _plant("BranchCall", branch_call_deriv)
TwoD = _plant("TwoD", two_d_deriv)
Sometimes, Early = _disturbance("Sometimes", sometimes_dist), _disturbance("Early", early_dist)


@pytest.mark.parametrize("plant, dist, private, shared", [
    (RowsFirst(), None, {"K0", "K3", "xs", "dd"}, set()),
    (Stale(), None, {"xs", "dd"}, {"K0", "K1", "K2", "K3"}),
    (LoopVarRows(), None, {"xs", "dd"}, {"K0", "K1", "K2", "K3"}),
    (BranchCall(), None, {"xs", "dd"}, {"K0", "K1", "K2", "K3"}),
    (TwoD(), Sometimes(), {"K0", "xs"}, {"dd"}),
    (TwoD(), Early(), {"K0", "xs"}, {"dd"}),
    (TwoD(), rc.disturbances.SumOfSines(amplitude=((0.5,), (0.2,)), omega=((30.0,), (7.0,))), {"K0", "dd"}, set())])
def test_a_buffer_read_before_the_loop_writes_it_stays_in_the_block(monkeypatch, plant, dist, private, shared):
    """A row a lane function reads before anything in the loop wrote it (its value from an earlier stage or
    period) keeps the block's buffer, and both builds give the same bits; rows written first are private."""
    kw = {} if dist is None else {"disturbance": dist}
    got, c, n = _private(monkeypatch, plant, StateFeedback(K=[[1.0, 2.0]]),
                         np.array([[0.3, -0.2]] * 33) * np.linspace(-2, 2, 33)[:, None] + 0.01,
                         noise=rc.GaussianNoise(std=0.1) if dist is None else None, seed=3, **kw)
    assert private <= got and not shared & got
    _same(c, n)
    assert np.isfinite(c.x).all() and np.ptp(c.x[:, -1, 1]) > 0.01


def powneg_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0] + 1e-3 * x[0] ** -2             # numba raises ZeroDivisionError at x[0] == 0, either error model


PowNeg = _plant("PowNeg", powneg_deriv)


def test_a_negative_integer_power_of_zero_on_the_blocked_kernel_says_which_kernel_to_use(monkeypatch):
    """The blocked kernel cannot tell the lane that raised, so the batch stops, on both builds, with an error that
    names the combination and the fix; the scalar kernel runs it with that sample stopped (status raised)."""
    x0 = np.tile([[0.5, 1.0]], (40, 1))
    x0[5, 0] = 0.0
    for build in ("c", "numba"):
        monkeypatch.setenv("ROBUSTCTL_BLOCKED", build)
        with pytest.raises(ZeroDivisionError, match=r"PowNeg \+ StateFeedback .* Fix: run it with kernel=\"scalar\""):
            rc.simulate(PowNeg(), StateFeedback(K=[[1.0, 1.0]]), x0, t_final=0.01, Ts=1e-3, kernel="blocked")
    monkeypatch.delenv("ROBUSTCTL_BLOCKED")
    r = rc.simulate(PowNeg(), StateFeedback(K=[[1.0, 1.0]]), x0, t_final=0.01, Ts=1e-3, kernel="scalar")
    assert r.status[5] == rc.Status.RAISED and (np.delete(r.status, 5) == 0).all()


# ---- the lane transform keeps Python's meaning where an alias or an unrolled loop could change it
def _branch_alias_deriv(t, x, u, d, p, dx):
    g = 0.0
    if x[0] > 0.0:
        g = p.k                       # one value or the other: not an alias of p.k
    j = 0
    for j in range(2):
        dx[j] = 0.0
    dx[0] = x[1]
    dx[1] += -g * x[0] + u[0] - 0.5 * j * x[1]         # after the loop j is 1, as in Python


@dataclass(frozen=True)
class _BranchAlias(rc.Plant):
    k: float = 2.0
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(_branch_alias_deriv)


def test_a_local_set_in_a_branch_and_an_unrolled_loops_index_keep_their_python_values(monkeypatch):
    """``g = 0.0; if c: g = p.k`` holds 0.0 or p.k by the branch (not an alias of p.k), and an unrolled loop's index
    holds its last value after the loop: both builds give the scalar kernel's values, with both branches taken."""
    plants = [_BranchAlias(k=1.0 + 0.1 * i) for i in range(BLOCK + 8)]
    x0 = np.array([[0.5 * (-1) ** i, 0.3] for i in range(len(plants))])
    kw = dict(t_final=0.5, Ts=1e-3)
    law = StateFeedback(K=[[1.0, 2.0]])
    c, n = _both(monkeypatch, plants, law, x0, **kw)
    _same(c, n)
    s = rc.simulate(plants, law, x0, kernel="scalar", **kw)
    np.testing.assert_allclose(c.x, s.x, rtol=1e-11, atol=1e-14)
    assert (x0[:, 0] < 0).any() and (x0[:, 0] > 0).any()          # both branches taken


def _log_base_deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = -x[0] + u[0] + 0.1 * math.log(2.0 + x[0], 10.0)


@dataclass(frozen=True)
class _LogBase(rc.Plant):
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(_log_base_deriv)


def test_a_two_argument_log_is_not_rewritten_as_the_natural_log():
    """``math.log(x, 10.0)`` is not rewritten as vlog(x), which would drop the base: the lane transform refuses it,
    and the scalar kernel reports what numba says of it."""
    from robustctl.engine.kernels import BlockedFallback
    from robustctl.engine.linker import KernelBuildError
    with pytest.warns(BlockedFallback, match=r"math.log with 2 arguments"), pytest.raises(KernelBuildError):
        rc.simulate([_LogBase()] * 3, StateFeedback(K=[[1.0, 2.0]]), [0.5, 0.0], t_final=0.05, Ts=1e-3,
                    kernel="blocked")


TABLE = (1.0, 5.0)                 # a module-level table of numbers


def _folded_cos_deriv(t, x, u, d, p, dx):
    acc = 0.0
    for j in range(3):
        acc += math.cos(2.0 * j)                     # cos(4.0) in the last copy: beyond 3 rad
    for j in range(20):                              # not unrolled: LLVM may still fold each value
        acc += 1e-3 * math.sin(0.5 * j)
    dx[0] = x[1]
    dx[1] = -p.k * x[0] + u[0] + 0.01 * acc + 0.01 * math.cos(TABLE[1])


@dataclass(frozen=True)
class _FoldedCos(rc.Plant):
    k: float = 1.0
    state_names = ("a", "b")
    input_names = ("u",)
    deriv = staticmethod(_folded_cos_deriv)


def test_trig_of_loop_indices_and_of_a_module_table_beyond_three_radians_is_right_on_both_builds(monkeypatch):
    """The index of a loop over a constant range and an entry of a module-level tuple have one value for the run:
    LLVM folds such a cosine when it compiles, losing a small form's range flag (NaN for every sample,
    `nonfinite`), so they take the safe form: the numba build gives the scalar kernel's values."""
    plants = [_FoldedCos(k=1.0 + 0.05 * i) for i in range(BLOCK + 3)]
    x0 = np.tile([[0.4, 0.0]], (len(plants), 1))
    kw = dict(t_final=0.2, Ts=1e-3)
    law = StateFeedback(K=[[1.0, 2.0]])
    monkeypatch.setenv("ROBUSTCTL_BLOCKED", "numba")
    n = rc.simulate(plants, law, x0, kernel="blocked", **kw)
    monkeypatch.delenv("ROBUSTCTL_BLOCKED")
    s = rc.simulate(plants, law, x0, kernel="scalar", **kw)
    assert n.info["kernel"] == "blocked" and n.info["build"] == "numba"
    assert (n.status == 0).all() and (s.status == 0).all()
    np.testing.assert_allclose(n.x, s.x, rtol=1e-12, atol=1e-14)


GAIN = 1.0                         # read by the plant below; a notebook changes it and defines the plant again


def _gain_plant():
    """A new plant class and function object (the same text) each call, as a notebook cell run again makes."""
    def deriv(t, x, u, d, p, dx):
        dx[0] = x[1]
        dx[1] = GAIN * u[0] - p.k * x[0]
    return make_dataclass("GainPlant", [("k", float, 0.5)], bases=(rc.Plant,), frozen=True,
                          namespace={"state_names": ("a", "b"), "input_names": ("u",), "deriv": staticmethod(deriv)})


def test_a_global_changed_and_the_plant_defined_again_is_a_new_blocked_c_build(monkeypatch):
    """The generated text names the global by an alias (``_rc_g0_GAIN``): the same text with another value is
    another build (the in-process memo holds the values)."""
    import sys
    law = StateFeedback(K=[[1.0, 2.0]])
    got = []
    for g in (1.0, 3.0):
        monkeypatch.setattr(sys.modules[__name__], "GAIN", g)
        P = _gain_plant()
        b = rc.simulate([P()] * 3, law, [1.0, 0.0], t_final=0.2, Ts=1e-3, kernel="blocked")
        s = rc.simulate([P()] * 3, law, [1.0, 0.0], t_final=0.2, Ts=1e-3, kernel="scalar")
        assert b.info["build"] == "c"
        np.testing.assert_allclose(b.x, s.x, rtol=1e-12, atol=1e-15)
        got.append(b.x)
    assert np.abs(got[0] - got[1]).max() > 1e-3
