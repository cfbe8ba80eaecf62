"""The C twin of vmath (engine/cvmath.py): compiled by gcc with -O3 -march=native (vectorised), it
gives the bits of the numba functions, on a million arguments over every scale and on the edges."""
import ctypes
import math
import shutil
import subprocess

import numba
import numpy as np
import pytest

from robustctl.engine import cvmath, vmath

UNARY = ("cos", "sin", "cos_small", "sin_small", "log", "log_u01", "sqrt", "sign", "cos_safe", "sin_safe")

_WRAPPERS = "".join(
    f"void {name}_arr(const double *a, double *out, long n)\n"
    f"{{ for (long i = 0; i < n; i++) out[i] = rc_v{name}(a[i]); }}\n" for name in UNARY) + r"""
void sincos_arr(const double *a, double *s, double *c, long n)
{ for (long i = 0; i < n; i++) rc_vsincos(a[i], &s[i], &c[i]); }
void sincos_turn_arr(const double *a, double *s, double *c, long n)
{ for (long i = 0; i < n; i++) rc_vsincos_turn(a[i], &s[i], &c[i]); }
int flag_after_cos(double x, double *out)
{ rc_fp_flag_clear(); out[0] = rc_vcos(x); return rc_fp_flag_clear(); }
"""

CFLAGS = ["-O3", "-march=native", "-ffp-contract=off", "-fno-math-errno", "-fPIC", "-shared"]


def build_test_library(folder):
    """SOURCE and array wrappers compiled by gcc (vectorised) and loaded with ctypes; None without gcc."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    src = folder / "cvmath_test.c"
    src.write_text(cvmath.source() + _WRAPPERS)
    lib_path = folder / "cvmath_test.so"
    subprocess.run([gcc, *CFLAGS, "-fopt-info-vec-optimized=" + str(folder / "vec.txt"),
                    "-o", str(lib_path), str(src), "-lm"], check=True)
    lib = ctypes.CDLL(str(lib_path))
    dp = ctypes.POINTER(ctypes.c_double)
    for name in UNARY:
        getattr(lib, name + "_arr").argtypes = [dp, dp, ctypes.c_long]
    lib.sincos_arr.argtypes = [dp, dp, dp, ctypes.c_long]
    lib.sincos_turn_arr.argtypes = [dp, dp, dp, ctypes.c_long]
    lib.flag_after_cos.argtypes = [ctypes.c_double, dp]
    lib.flag_after_cos.restype = ctypes.c_int
    return lib


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    built = build_test_library(tmp_path_factory.mktemp("cvmath"))
    if built is None:
        pytest.skip("no gcc")
    return built


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def _c_unary(lib, name, a):
    out = np.empty_like(a)
    getattr(lib, name + "_arr")(_ptr(a), _ptr(out), a.size)
    return out


def _numba_loop(fn):
    @numba.njit(error_model="numpy")
    def loop(a, out):
        for i in range(a.shape[0]):
            out[i] = fn(a[i])
    return loop


_NUMBA = {name: _numba_loop(getattr(vmath, "v" + name)) for name in UNARY}


@numba.njit(error_model="numpy")
def _numba_sincos(a, s, c):
    for i in range(a.shape[0]):
        s[i], c[i] = vmath.vsincos(a[i])


@numba.njit(error_model="numpy")
def _numba_sincos_turn(a, s, c):
    for i in range(a.shape[0]):
        s[i], c[i] = vmath.vsincos_turn(a[i])


def _edges():
    e = [0.0, -0.0, 1.0, -1.0, math.pi / 2, math.pi, 5e-324, -5e-324, 2.2250738585072014e-308,
         np.inf, -np.inf, np.nan, -np.nan, 1e300, -1e300, 1.7976931348623157e308]
    for c in (vmath.REDUCTION_LIMIT, vmath.SMALL_LIMIT):
        v = c
        near = [c]
        for _ in range(3):
            near += [np.nextafter(near[-1], np.inf)]
        v = c
        for _ in range(3):
            v = np.nextafter(v, 0.0)
            near.append(v)
        e += near + [-x for x in near]
    return np.array(e)


def _arguments(seed=0):
    rng = np.random.default_rng(seed)
    n = 200_000
    mag = 10.0 ** rng.uniform(-300, 300, n)
    parts = [rng.uniform(-3.0, 3.0, n), rng.uniform(-100.0, 100.0, n), mag * rng.choice([-1.0, 1.0], n),
             rng.uniform(0.0, 2 * np.pi, n),
             np.arange(-50_000, 50_000) * (np.pi / 2) + rng.integers(-3, 4, 100_000) * 1e-16,   # near k pi/2
             10.0 ** rng.uniform(0, 6.1, n) * rng.choice([-1.0, 1.0], n),       # up to beyond REDUCTION_LIMIT
             _edges()]
    return np.concatenate(parts)


def _log_arguments(seed=1):
    rng = np.random.default_rng(seed)
    n = 300_000
    sub = rng.integers(1, 2 ** 52, 100_000).view(np.float64)                 # positive subnormals
    parts = [10.0 ** rng.uniform(-323, 308, n), rng.uniform(0.5, 2.0, n), sub,
             -10.0 ** rng.uniform(-300, 300, 10_000), _edges()]
    return np.concatenate(parts)


def _same_bits(got, want):
    """Bit for bit, except that any two nans are equal (their sign and payload are the processor's)."""
    bits = got.view(np.int64) == want.view(np.int64)
    both_nan = np.isnan(got) & np.isnan(want)
    bad = ~(bits | both_nan)
    assert not bad.any(), (f"{bad.sum()} differ, e.g. x index {np.flatnonzero(bad)[:5]}: "
                           f"{got[bad][:5]!r} vs {want[bad][:5]!r}")


def _same_bits_exact(got, want):
    assert np.array_equal(got.view(np.int64), want.view(np.int64)), \
        f"{np.count_nonzero(got.view(np.int64) != want.view(np.int64))} differ"


def _uniforms(seed=2):
    """The noise generator's uniform draws (rng._u01: (m + 1) 2**-53 for a 53-bit m): random ones, the ends
    of the range, and the neighbours of the mantissa bounds where fdlibm's log changes its reconstruction
    (the high mantissa word at 0x6147A and 0x6B851), in every binade from 2**-53 to 1."""
    rng = np.random.default_rng(seed)
    m = rng.integers(0, 2 ** 53, 300_000, dtype=np.uint64)
    a = [(m.astype(np.float64) + 1.0) * 2.0 ** -53, 2.0 ** -53 * np.arange(1, 2000), 1.0 - 2.0 ** -53 * np.arange(2000)]
    for e in range(-53, 0):
        for hm in (0x6147A, 0x6B851):
            w = np.uint64(((1023 + e) << 20) | hm) << np.uint64(32)
            a.append((w + np.arange(-5, 6, dtype=np.int64).astype(np.uint64) * np.uint64(2 ** 32)
                      + np.uint64(0x80000000)).view(np.float64))
    a = np.concatenate(a)
    return a[(a >= 2.0 ** -53) & (a <= 1.0)]


@pytest.mark.parametrize("name", UNARY)
def test_c_twin_gives_the_numba_bits(lib, name):
    a = {"log": _log_arguments(), "log_u01": _uniforms()}.get(name, _arguments())
    if name == "sqrt":
        a = np.abs(a)                                  # and the negative ones below
        a = np.concatenate([a, -a[:1000]])
    want = np.empty_like(a)
    _NUMBA[name](a, want)
    got = _c_unary(lib, name, a)
    if name.endswith("_safe"):
        _same_bits(got, want)                          # beyond the limit both are the C library's value
        finite = np.abs(a) < vmath.REDUCTION_LIMIT
        _same_bits_exact(got[finite], want[finite])
    else:
        _same_bits_exact(got, want)                    # nans included: the same operations give the same nan


@pytest.mark.parametrize("turn", [False, True], ids=["sincos", "sincos_turn"])
def test_c_twin_sincos_gives_the_numba_bits(lib, turn):
    a = 2.0 * np.pi * _uniforms() if turn else _arguments()
    s, c = np.empty_like(a), np.empty_like(a)
    (_numba_sincos_turn if turn else _numba_sincos)(a, s, c)
    cs, cc = np.empty_like(a), np.empty_like(a)
    (lib.sincos_turn_arr if turn else lib.sincos_arr)(_ptr(a), _ptr(cs), _ptr(cc), a.size)
    _same_bits_exact(cs, s)
    _same_bits_exact(cc, c)


def test_noise_forms_give_the_general_functions_bits_on_the_generators_arguments(lib):
    """vlog_u01 and vsincos_turn leave out selects that cannot apply to a uniform draw in [2**-53, 1] and an
    angle 2 pi times one: on those arguments (both reconstructions of the log, every quadrant of the angle)
    they give vlog's and vsincos's bits, in numba and in C."""
    a = _uniforms()
    assert (a < 2.0 ** -52).any() and (a == 1.0).any()
    hm = (a.view(np.int64) >> 32) & 0xFFFFF
    assert ((hm > 0x6147A) & (hm < 0x6B851)).any() and ((hm < 0x6147A) | (hm > 0x6B851)).any()
    _same_bits_exact(_c_unary(lib, "log_u01", a), _c_unary(lib, "log", a))
    want, got = np.empty_like(a), np.empty_like(a)
    _NUMBA["log"](a, want)
    _NUMBA["log_u01"](a, got)
    _same_bits_exact(got, want)
    th = 2.0 * np.pi * a
    assert set(np.floor(th / (np.pi / 2)).astype(int)) >= {0, 1, 2, 3}
    s, c, s1, c1 = (np.empty_like(th) for _ in range(4))
    _numba_sincos(th, s, c)
    _numba_sincos_turn(th, s1, c1)
    _same_bits_exact(s1, s)
    _same_bits_exact(c1, c)
    lib.sincos_turn_arr(_ptr(th), _ptr(s1), _ptr(c1), th.size)
    _same_bits_exact(s1, s)
    _same_bits_exact(c1, c)


def test_c_flag_function_reports_an_argument_beyond_the_reduction_range(lib):
    out = np.empty(1)
    assert lib.flag_after_cos(2.0 ** 21, _ptr(out)) == 1 and np.isnan(out[0])
    assert lib.flag_after_cos(1.0, _ptr(out)) == 0 and abs(out[0] - math.cos(1.0)) <= 2 * np.spacing(math.cos(1.0))
    assert lib.flag_after_cos(np.nextafter(vmath.REDUCTION_LIMIT, 0.0), _ptr(out)) == 0
    assert lib.flag_after_cos(vmath.REDUCTION_LIMIT, _ptr(out)) == 1


def test_small_c_forms_keep_the_full_bits_within_three_radians(lib):
    a = np.random.default_rng(3).uniform(-3.0, 3.0, 200_000)
    for small, full in (("cos_small", "cos"), ("sin_small", "sin")):
        _same_bits_exact(_c_unary(lib, small, a), _c_unary(lib, full, a))
