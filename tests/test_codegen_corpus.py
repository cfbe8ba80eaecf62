"""Construct-level corpus of the C translator: every construct it accepts, compiled with gcc
(-Wall -Wextra -Werror) and compared with numba (what the engine runs) and with plain Python on
negative and edge inputs (signed zeros, infinities, NaN, huge and tiny numbers); and every
construct it must refuse, refused with the file and line of the Python source."""
import ctypes
import itertools
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from robustctl.codegen.c import ARRAY, CodegenError, Translator

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")

EDGE = [-2.5, -1.0, -0.0, 0.0, 0.5, 3.0, 1e300, -1e-300, math.inf, -math.inf, math.nan]
INTS = [-7.9, -7.0, -2.0, -1.0, 0.0, 1.0, 2.5, 7.0]


# ---------------------------------------------------------------------- the constructs (x in, out out)
def arith(x, out):
    out[0] = x[0] + x[1]
    out[1] = x[0] - x[1]
    out[2] = x[0] * x[1]
    out[3] = -x[0]
    out[4] = +x[1]
    out[5] = x[0] ** 2
    out[6] = x[0] / x[1]


def power(x, out):
    out[0] = x[0] ** 3
    out[1] = x[0] ** x[1]
    out[2] = math.pow(x[0], 0.5)


def compare(x, out):
    out[0] = 1.0 if x[0] < x[1] <= x[2] else 0.0
    out[1] = 1.0 if x[0] == x[1] or x[1] != x[2] else 0.0
    out[2] = 1.0 if not (x[0] >= x[1]) and x[2] > x[0] else 0.0


def minmax(x, out):
    out[0] = max(x[0], x[1])
    out[1] = min(x[0], x[1])
    out[2] = abs(x[0])
    out[3] = max(x[1], x[0])


def sign(x, out):
    out[0] = np.sign(x[0])
    out[1] = np.sign(int(x[1]))


def math1(x, out):
    out[0] = math.sin(x[0]) + math.cos(x[0])
    out[1] = math.tanh(x[0])
    out[2] = math.atan(x[0])
    out[3] = 0.0
    out[4] = math.sqrt(x[0])
    out[5] = math.exp(x[0])
    out[6] = math.log(x[0])
    out[7] = math.fabs(x[0]) + math.cosh(x[0]) * 0.0 + math.sinh(0.0)
    out[8] = math.expm1(x[0]) + math.log1p(abs(x[0]))


def rounding(x, out):
    out[0] = math.floor(x[0]) - math.ceil(x[0])
    out[1] = math.floor(x[0]) * 0.5


def math2(x, out):
    out[0] = math.atan2(x[0], x[1])
    out[1] = math.copysign(x[0], x[1])
    out[2] = math.hypot(x[0], x[1])


def ints(x, out):
    a = int(x[0])
    b = int(x[1])
    out[0] = a + b
    out[1] = a - b
    out[2] = a * b
    out[3] = abs(a)
    out[4] = max(a, b)
    out[5] = min(a, b)
    out[6] = a ** 3
    out[7] = float(a) + a / 2
    out[8] = a ** 0


def floordiv(x, out):
    for i in range(x.shape[0]):
        out[i] = (i * 5 + 3) // 4 + (i % 3) + x.shape[0] // 2


def divmod_signed(x, out):
    a = int(x[0])
    b = int(x[1])
    out[0] = a // b                                   # Python floors: -7 // 2 == -4, 7 // -2 == -4
    out[1] = a % b                                    # the divisor's sign: -7 % 2 == 1, 7 % -2 == -1
    out[2] = (a * 3) // (abs(b) + 1) + (a - 5) % (abs(b) + 2)
    m = x.shape[0] + 3                                # assigned only from non-negative values: C's operators
    out[3] = float(a // 2) + (a % 3) + (m // 2) * 10  # a literal divisor, a left operand of either sign


_K1 = np.uint64(0xBF58476D1CE4E5B9)
_K2 = np.uint64(0x94D049BB133111EB)
_MASK = np.uint64(0xFFFFFFFF)
_S3, _S7, _S11 = np.uint64(3), np.uint64(7), np.uint64(11)


def hash64(x, out):
    z = np.uint64(int(x[0])) ^ _K1                    # a negative int wraps, as numba's np.uint64
    z = (z ^ (z >> _S7)) * _K2 + np.uint64(int(x[1]))  # the product wraps modulo 2**64
    out[0] = float(z >> _S11)
    out[1] = float(z & _MASK)
    out[2] = float((z << _S3) | (z - _K2))


@njit
def _half(n):
    return n // 2                                     # an int: the caller's local is an int too


def int_edges(x, out):
    a = -9223372036854775807 - 1                      # INT64_MIN
    b = int(x[0])
    if b != 0:
        out[0] = float(a // b)                        # numba: 0 for INT64_MIN // -1 (the overflow)
        out[1] = float(a % b)
    for k in range(1):
        m = int(x[1]) + 9007199254740993             # beyond 2**53: exact only as an int
    c = _half(m)                                      # typed by what _half returns once m's kind is known
    out[2] = float(c * 2 - m)
    out[3] = 1.0 if math.isfinite(b) and not math.isnan(b) else 0.0     # of an int: a real's test
    big = np.uint64(18446744073709551615)             # a uint64 literal beyond INT64_MAX
    out[4] = float((big >> _S3) & _MASK)


def loops(x, out):
    s = 0.0
    i = -1
    for i in range(x.shape[0]):
        if x[i] < -2.0:
            break
        if x[i] == 0.0:
            continue
        s += x[i]
    out[0] = s
    out[1] = i                     # the last index the loop reached, as in Python
    c = 0
    for j in range(1, x.shape[0], 2):
        c += j
    out[2] = c
    for k in range(3):
        k = k * 10                 # rebinding the index does not change the iteration (Python)
        out[3] += k
    for q in range(0):
        out[4] = 99.0
    t = 0
    for m in range(2, 5):
        for n in range(m):
            t += m * n
    out[5] = t


@njit
def total(a):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i]
    return s


@njit
def fill(a, v):
    for i in range(a.shape[0]):
        a[i] = v * i


def arrays(x, out):
    w = np.zeros(3)
    e = np.empty(2)
    fill(e, x[0])
    w[1] = x[1]
    out[0] = w[0] + w[1] + w[2] + e[0] + e[1]
    out[1] = total(x[1:3]) + total(x[:2])
    m = x.reshape((2, 2))
    out[2] = m[1, 0] - m[0, 1]
    out[3] = x[-1] + x[-2]
    out[4] = total(x[-2:]) + x.shape[0]
    r = m[1]
    out[5] = r[0] * r[1]


def augmented(x, out):
    s = x[0]
    s += x[1]
    s -= 1.0
    s *= x[1]
    s /= 4.0
    out[0] = s
    out[1] = 1.0
    out[1] *= x[0]
    out[2] = 2.0
    out[2] -= x[1]
    n = 3
    n += 2
    n *= -2
    out[3] = n


def swap(x, out):
    a, b = x[0], x[1]
    a, b = b, a + b
    out[0] = a
    out[1] = b
    out[1], out[0] = out[0], out[1]


def branches(x, out):
    if x[0] > 0.0:
        out[0] = 1.0
    elif x[0] < 0.0:
        out[0] = -1.0
    else:
        if x[1] > 0.0:
            out[0] = 0.5
        else:
            out[0] = -0.5
    out[1] = x[0] if x[0] > x[1] else x[1]


def bits(x, out):
    a = int(x[0])
    b = int(x[1])
    out[0] = a & b
    out[1] = a | b
    out[2] = a ^ b
    out[3] = a >> 1                                   # arithmetic: -7 >> 1 is -4
    out[4] = a << 3
    out[5] = (a ^ -1) & 0xFF


@njit
def _sum_and_count(a, b):
    return a + b, int(a) - 1                          # a real and an int, through pointers in C


@njit
def _forwarded(a):
    return _sum_and_count(a, 2.0)                     # returns what the callee returns


def tuples(x, out):
    s, n = _sum_and_count(x[0], x[1])
    out[0] = s
    out[1] = n
    t, m = _forwarded(x[0])
    out[2] = t * m
    m, t = _sum_and_count(t, 1.0)                     # into names already bound to the other kinds
    out[3] = m + t


#: (function, input length, output length, inputs, compare with plain Python too)
CASES = [
    (arith, 2, 7, EDGE, True),
    (power, 2, 3, [v for v in EDGE if not v < 0 and not (v == 0 and math.copysign(1, v) < 0)], True),
    (compare, 3, 3, EDGE[::2], True),
    (minmax, 2, 4, EDGE, True),
    (sign, 2, 2, EDGE[:9], False),           # numba's np.sign(-0.0) is -0.0, NumPy's 0.0: C follows numba
    (math1, 1, 9, EDGE, True),
    (rounding, 1, 2, [-2.5, -1.0, -0.0, 0.0, 0.5, 3.0, -1e-300, 1e15], True),   # numba: int64 (no inf, NaN, 1e300)
    (math2, 2, 3, EDGE, True),
    (ints, 2, 9, INTS, True),
    (divmod_signed, 2, 4, INTS, True),
    (hash64, 2, 3, INTS, False),             # Python's ints are unbounded (no wrap): numba only
    (floordiv, 8, 8, [0.0], True),
    (loops, 6, 6, [-3.0, -1.0, 0.0, 2.0], True),
    (arrays, 4, 6, [-2.0, -0.0, 1.5, math.inf], True),
    (augmented, 2, 4, EDGE, True),
    (swap, 2, 2, EDGE, True),
    (branches, 2, 2, EDGE, True),
    (bits, 2, 6, INTS, True),
    (tuples, 2, 4, INTS, True),
]


def _inputs(n_in, values):
    if n_in <= 3:
        return [np.array(v) for v in itertools.product(values, repeat=n_in)]
    rng = np.random.default_rng(15)                       # longer inputs: every value in every slot, then random
    rows = [np.full(n_in, v) for v in values] + [rng.choice(values, n_in) for _ in range(40)]
    return [np.array(r, dtype=float) for r in rows]


def _same(a, b):
    """Equal as float64 bit patterns up to NaN payloads (signed zeros must agree)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a[a == 0]), np.signbit(b[b == 0]))


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    tr = Translator()
    names = {fn.__name__: tr.function(fn, (ARRAY, ARRAY), top=True).name for fn, *_ in CASES}
    wrappers = "\n".join(f"void w_{py}(double *x, int n, double *out, int m) {{ {c}(x, n, out, m); }}"
                         for py, c in names.items())
    folder = tmp_path_factory.mktemp("corpus")
    (folder / "corpus.c").write_text("#include <math.h>\n#include <stdint.h>\n\n" + tr.source() + "\n\n" + wrappers + "\n")
    r = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-fPIC", "-shared",
                        str(folder / "corpus.c"), "-lm", "-o", str(folder / "corpus.so")], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr + (folder / "corpus.c").read_text()
    return ctypes.CDLL(str(folder / "corpus.so"))


@pytest.mark.parametrize("case", CASES, ids=[c[0].__name__ for c in CASES])
def test_construct_matches_python(case, lib):
    fn, n_in, n_out, values, python_too = case
    jit = njit(fn)
    cfn = getattr(lib, f"w_{fn.__name__}")
    dp = ctypes.POINTER(ctypes.c_double)
    cfn.argtypes = [dp, ctypes.c_int, dp, ctypes.c_int]
    compared = 0
    for x in _inputs(n_in, values):
        x = np.ascontiguousarray(x, dtype=float)
        want = np.zeros(n_out)
        try:
            with np.errstate(all="ignore"):
                jit(x.copy(), want)
        except (ZeroDivisionError, ValueError, OverflowError):
            continue                    # numba raises (Python semantics); C has no exceptions: not compared
        got = np.zeros(n_out)
        cfn(x.ctypes.data_as(dp), n_in, got.ctypes.data_as(dp), n_out)
        assert _same(got, want), (fn.__name__, x, got, want)
        if python_too:
            py = np.zeros(n_out)
            try:
                with np.errstate(all="ignore"):
                    fn(x.copy(), py)
            except (ZeroDivisionError, ValueError, OverflowError):
                pass                    # Python raises where numba returns inf/nan (math.exp(1e300), sqrt(-1))
            else:
                assert _same(got, py), (fn.__name__, x, got, py)
        compared += 1
    assert compared >= 1


# ---------------------------------------------------------------------- what must be refused
def u64_mixed(x, out):
    out[0] = float(np.uint64(int(x[0])) + 1)          # refused: numba computes uint64 + int64 in float64


def u64_compare(x, out):
    out[0] = 1.0 if np.uint64(int(x[0])) > 1 else 0.0  # refused: numba compares uint64 with int64 in float64


def step_negative(x, out):
    for i in range(3, 0, -1):                         # refused: a negative step
        out[i] = 1.0


def step_computed(x, out):
    s = x.shape[0]
    for i in range(0, 4, s):                          # refused: a computed step
        out[i] = 1.0


def int_pow_var(x, out):
    a = int(x[0])
    out[0] = 2 ** a                                   # refused: a negative a gives a float in Python


def chained(x, out):
    a = b = x[0]                                      # refused: a chained assignment
    out[0] = a + b


def shift_computed(x, out):
    out[0] = 1 << int(x[0])                           # refused: a computed shift count


def bit_of_real(x, out):
    out[0] = int(x[0]) & 1.5                          # refused: a bit operation of a real


def tuple_indexed(x, out):
    out[0] = _sum_and_count(x[0], x[1])[0]            # refused: several values used as one


@pytest.mark.parametrize("fn, what", [(u64_mixed, "uint64 arithmetic with a signed integer"),
                                      (shift_computed, "shift by other than an integer literal"),
                                      (bit_of_real, "BitAnd of a real"),
                                      (tuple_indexed, "a call returning several values"),
                                      (u64_compare, "comparison of a uint64 with another type"),
                                      (step_negative, "range step other than a positive integer literal"),
                                      (step_computed, "range step other than a positive integer literal"),
                                      (int_pow_var, "int \\*\\* int"),
                                      (chained, "chained assignment")])
def test_untranslatable_is_refused_with_file_and_line(fn, what):
    import inspect
    lines, first = inspect.getsourcelines(fn)
    line = first + next(i for i, s in enumerate(lines) if "# refused" in s)
    with pytest.raises(CodegenError, match=what) as e:
        Translator().function(fn, (ARRAY, ARRAY), top=True)
    assert f"{fn.__name__}, line {line} of {__file__}" in str(e.value)


# ---------------------------------------------------------------------- the C loop's own constructs
def _alone(tr: Translator, fn, ret: str = "void", prelude: str = "") -> str:
    """The shared library (its path) of ``fn`` translated by ``tr`` on its own, called as ``w(x, n, out, m)``
    (returning ``ret``), compiled with gcc -Wall -Wextra -Werror."""
    name = tr.function(fn, (ARRAY, ARRAY), top=True).name
    back = "" if ret == "void" else "return "
    src = ("#include <math.h>\n#include <stdint.h>\n" + prelude + tr.source()
           + f"\n{ret} w(double *x, long long n, double *out, long long m) {{ {back}{name}(x, n, out, m); }}\n")
    folder = Path(tempfile.mkdtemp())
    (folder / "t.c").write_text(src)
    r = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-fPIC", "-shared",
                        str(folder / "t.c"), "-lm", "-o", str(folder / "t.so")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr + src
    return str(folder / "t.so")


def _against_numba(tr, fn, inputs, n_out: int, prelude: str = ""):
    """``fn`` translated by ``tr`` on its own and compiled (:func:`_alone`), its outputs compared bit for bit with
    numba's on every input; returns numba's build of ``fn`` (for the edge values a test asserts)."""
    lib = ctypes.CDLL(_alone(tr, fn, prelude=prelude))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.w.argtypes = [dp, ctypes.c_longlong, dp, ctypes.c_longlong]
    jit = njit(fn)
    for x in inputs:
        x = np.ascontiguousarray(x, dtype=float)
        want, got = np.zeros(n_out), np.zeros(n_out)
        with np.errstate(all="ignore"):
            jit(x, want)
        lib.w(x.ctypes.data_as(dp), x.size, got.ctypes.data_as(dp), n_out)
        assert _same(got, want), (fn.__name__, x, got, want)
    return jit


def _in_child(so: str, x, n_out: int) -> list:
    """The outputs of ``w(x, len(x), out, n_out)`` of the library ``so`` (:func:`_alone`), called in a child process
    (a call that never returns times out instead of hanging the suite)."""
    probe = (f"import ctypes, numpy as np; lib = ctypes.CDLL({so!r}); dp = ctypes.POINTER(ctypes.c_double)\n"
             f"x = np.array({[float(v) for v in x]!r}); o = np.zeros({n_out})\n"
             f"lib.w(x.ctypes.data_as(dp), ctypes.c_longlong(x.size), o.ctypes.data_as(dp), ctypes.c_longlong({n_out}))\n"
             f"print([float(v) for v in o])")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out
    return eval(out.stdout)


def trier(x, out):
    n = 0
    for k in range(x.shape[0]):
        try:
            if 1.0 / x[k] < 0.4:                      # the test divides: it is computed, then the jump (C's
                n += 100                              # 1 / 0 gives 0 here: the branch must not run)
            out[k] += 2.0 / (x[k] - 1.0)              # a statement that divides
            n += 1
        except Exception:                             # numba: a ZeroDivisionError, the rest of the body skipped
            out[k] = -10.0 - k
            if k > 3:
                break
    return n


def test_try_except_in_the_c_loop_is_numbas_zero_division_exception():
    """``try``/``except Exception`` as the C loop translates it (Translator(zero_division=True)): a division by
    zero in an ``if`` test or a statement jumps to the handler, which clears the flag, so the next iteration
    runs; numba's ZeroDivisionError gives the same outputs, on inputs where each statement raises."""
    tr = Translator("float64", zero_division=True, integer="long long", length="long long", try_modules=(__name__,))
    lib = ctypes.CDLL(_alone(tr, trier, "long long", "static __thread int rc_zerodiv;\n"))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.w.argtypes, lib.w.restype = [dp, ctypes.c_longlong, dp, ctypes.c_longlong], ctypes.c_longlong
    x = np.array([2.0, 0.0, 1.0, 3.0, 0.5, 1.0, 0.0, 4.0])     # raises in the test (0), the statement (1), neither
    want, got = np.zeros(8), np.zeros(8)
    n_want = njit(trier)(x, want)
    n_got = lib.w(x.ctypes.data_as(dp), 8, got.ctypes.data_as(dp), 8)
    assert n_got == n_want == 103 and _same(got, want), (n_got, got, want)
    assert list(want) == [2.0, -11.0, -12.0, 1.0, -4.0, -15.0, 0.0, 0.0]                  # broke at k = 5
    with pytest.raises(CodegenError, match="try/except"):
        Translator().function(trier, (ARRAY, ARRAY), top=True)           # hardware C: no exceptions
    with pytest.raises(CodegenError, match="try/except in a component"):  # the loop's own functions only
        Translator("float64", zero_division=True).function(trier, (ARRAY, ARRAY), top=True)


def powi_extreme(x, out):
    out[0] = x[0] ** int(x[1])                        # exponent INT64_MIN: numba raises OverflowError


def test_an_extreme_integer_power_returns():
    """x ** n with n = INT64_MIN: rc_powi's exponent is unsigned (a signed one overflowed and never reached 0: the
    call did not return); numba raises OverflowError there, C gives the C library's pow."""
    so = _alone(Translator("float64", integer="long long", length="long long"), powi_extreme)
    assert _in_child(so, [1.5, -9.223372036854775808e18], 1) == [0.0]     # 1.5 ** -2**63 underflows to 0


def test_64_bit_integer_edges_give_numbas_answers():
    """The C loop's integers (long long, as numba's int64): INT64_MIN // -1 (numba: 0), a helper's int result typed
    an int where its argument's kind is known only in a later inference pass (beyond 2**53), math.isfinite of an
    int and a uint64 literal beyond INT64_MAX."""
    jit = _against_numba(Translator("float64", integer="long long", length="long long"), int_edges,
                         _inputs(2, INTS), 5)
    want = np.zeros(5)
    jit(np.array([-1.0, 2.0]), want)
    assert want[0] == 0.0 and want[2] == -1.0 and want[4] == float(2**32 - 1)     # the edges numba gives


def shifts64(x, out):
    a = int(x[0])
    out[0] = (a << 62) >> 62                          # into and past the sign bit: numba's int64 wraps
    out[1] = a >> 63                                  # 0 or -1
    out[2] = (a << 1) ^ (a >> 2)


def selected(x, out):
    a = x[0] * 1e300                                  # both arms computed: the selects' arms overflow freely
    b, c = x[0], x[1]
    out[0] = a if b > c else c - 1.0
    out[1] = (1 if b == 0.0 else -1) if c < 0.0 else 7
    out[2] = math.copysign(c, b) if abs(b) > 0.5 else b
    out[3] = 1.0 if x[0] else 2.0                     # a real test: its truth (0.5 is true), not int(0.5)
    u = np.uint64(1) << np.uint64(32)
    out[4] = 1.0 if u else 2.0


def test_int64_shifts_and_selects_give_numbas_bits():
    """The constructs vmath's C build uses (engine/cvmath.py): int64 shifts that wrap into the sign bit (C's own
    signed << would be undefined there), arithmetic >> of negatives, and, with Translator(selects=True,
    inline=True), conditional expressions as selects whose arms are both computed, in inline functions."""
    tr = Translator("float64", integer="long long", length="long long", selects=True, inline=True)
    values = [-7.0, -2.0, -1.0, 0.0, 1.0, 3.0, 4.611686018427388e18, -4.611686018427388e18]
    jit = _against_numba(tr, shifts64, [[v] for v in values], 3)
    want = np.zeros(3)
    jit(np.array([-7.0]), want)
    assert list(want) == [1.0, -1.0, float(-14 ^ -2)]            # -7 << 62 wraps to 2**62: back to 1
    for hardware in (False, True):                    # the hardware translator's int is 32 bits: a uint64 test too
        tr = (Translator("float64", selects=True, inline=True) if hardware else
              Translator("float64", integer="long long", length="long long", selects=True, inline=True))
        _against_numba(tr, selected, _inputs(2, EDGE + [0.25]), 5, prelude="#include <stdint.h>\n")
        text = tr.source()
        assert "rc_selr(" in text and "rc_seli(" in text and "static inline __attribute__((always_inline))" in text


@njit
def _two_ints(a):
    return a, a + 1


@njit
def _mixed(a, c):
    if c > 0.0:
        return _two_ints(a)                           # (int, int) here, (real, int) below: numba makes (real, int)
    return 1.5, a


@njit
def _mixed_reversed(a, c):
    if c <= 0.0:
        return 1.5, a
    return _two_ints(a)


def forwarded_mixed(x, out):
    n = int(x[1])
    a, b = _mixed(n, x[0])
    out[0] = a
    out[1] = b
    c, d = _mixed_reversed(n, x[0])
    out[2] = c + d
    out[3] = n ^ (-9223372036854775807 - 1)           # INT64_MIN: folded by CPython, written as C allows


def test_forwarded_returns_of_other_kinds_give_numbas_bits():
    """``return f(...)`` where f returns other kinds than the function's other returns (numba unifies them, an int
    made a real): the callee writes temporaries of its own kinds (a pointer of the caller's kinds read int64 bits as
    a double), in either order of the returns."""
    jit = _against_numba(Translator("float64", integer="long long", length="long long"), forwarded_mixed,
                         _inputs(2, INTS), 4)
    want = np.zeros(4)
    jit(np.array([1.0, 3.0]), want)
    assert list(want[:3]) == [3.0, 4.0, 7.0]


def several_as_statement(x, out):
    _two_ints(int(x[0]))                              # refused: several values, discarded
    out[0] = 1.0


def several_as_test(x, out):
    if _two_ints(int(x[0])):                          # refused: several values as a truth
        out[0] = 1.0


def folded_beyond_int64(x, out):
    out[0] = int(x[0]) | (1 << 63)                    # refused: CPython folds 1 << 63, numba makes it a uint64


def literal_beyond_int64(x, out):
    out[0] = int(x[0]) ^ 0x8000000000000000           # refused: a uint64 literal in numba


@njit
def _some_paths(a):
    if a > 0.0:
        return a, 1.0                                 # and nothing otherwise: numba raises there


def falls_off(x, out):
    a, b = _some_paths(x[0])                          # refused (the callee's line)
    out[0] = a + b


def select_reads(x, out):
    i = int(x[0])
    out[0] = x[i] if i < 2 else 0.0                   # refused: a read that may be out of range, computed anyway


@njit
def _writes(out):
    out[1] = 1.0
    return 2.0


def select_calls(x, out):
    out[0] = _writes(out) if x[0] > 0.0 else 0.0      # refused: a call computed either way


@pytest.mark.parametrize("fn, what, selects", [
    (several_as_statement, "a call returning several values other than", False),
    (several_as_test, "a call returning several values other than", False),
    (folded_beyond_int64, "beyond int64", False),
    (literal_beyond_int64, "beyond int64", False),
    (falls_off, "does not end with return a, b", False),
    (select_reads, "array read in an arm", True),
    (select_calls, "a call in an arm", True)])
def test_what_several_values_literals_and_selects_refuse(fn, what, selects):
    import inspect
    tr = Translator("float64", integer="long long", length="long long", selects=selects)
    with pytest.raises(CodegenError, match=what) as e:
        tr.function(fn, (ARRAY, ARRAY), top=True)
    if fn is falls_off:                               # named at the callee's definition
        assert f"_some_paths, line {inspect.getsourcelines(_some_paths)[1] + 1} of {__file__}" in str(e.value)
    else:
        lines, first = inspect.getsourcelines(fn)
        line = first + next(i for i, s in enumerate(lines) if "# refused" in s)
        assert f"{fn.__name__}, line {line} of {__file__}" in str(e.value)
    with pytest.raises(CodegenError, match="zero_division"):
        Translator("float64", zero_division=True, selects=True).function(selected, (ARRAY, ARRAY), top=True)


def huge_step(x, out):
    c = 0
    last = -1
    for i in range(int(x[0]), 9223372036854775807, 4611686018427387904):
        c += 1                                        # 0, 2**62; a third step would pass INT64_MAX
        last = i
    out[0] = c
    out[1] = last


def test_a_range_whose_step_would_pass_int64_max_ends():
    """range(start, INT64_MAX, 2**62): the counter stops before it would pass the bound (k += step overflowed and
    wrapped below it: the loop never ended), in a child process (a hang times out)."""
    so = _alone(Translator("float64", integer="long long", length="long long"), huge_step)
    got = _in_child(so, [0.0, 0.0], 2)
    want = np.zeros(2)
    njit(huge_step)(np.array([0.0, 0.0]), want)
    assert got == list(want) == [2.0, float(2**62)]
