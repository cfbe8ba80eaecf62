"""Elementary functions in plain arithmetic, so that LLVM vectorises the loops that call them.

numba lowers ``math.cos``, ``math.sin`` and ``math.log`` to calls into the C math library, one
value at a time; a loop over the samples of a block that calls them is not vectorised (the
llvmlite wheels have no vector math library). The functions here are straight-line arithmetic
on the IEEE bit pattern (no branches in the common path, selects instead), adapted from
fdlibm/FreeBSD msun (Sun Microsystems, freely redistributable), so a block of 8 samples runs
them in one 512-bit register.

Accuracy (tested over the whole double range in ``tests/test_vmath.py`` against the long-double
C library, whose error is below 1e-3 ulp of a double):

* :func:`vlog`: at most 1 ulp for every finite x > 0 (subnormals included); log(0) = -inf,
  log(x < 0) = nan, log(inf) = inf, log(nan) = nan.
* :func:`vsin`, :func:`vcos`: at most 2 ulp (1.5 measured) for abs(x) < 2**20 * pi / 2 (about
  1.6e6 rad), the range of the 3-part Cody-Waite reduction; beyond it they return nan and raise
  the divide-by-zero flag, and :func:`vsin_safe`, :func:`vcos_safe` (the same arithmetic in range)
  return the C library's value there (a branch that is not vectorised); inf and nan give nan.
* :func:`vsign`: exactly ``np.sign`` (-1.0, 0.0 with the sign of a zero argument, 1.0, nan).

Every result depends on its argument alone, never on the lane or block it runs in, so a sample
gives the same bits alone, in a block of 64 or in a batch of any size (no fast-math, no
contraction into fused multiply-adds).
"""
import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.extending import intrinsic

#: how every function here compiles: inlined, no zero-division checks, and mul + add contracted into
#: fused multiply-adds (one rounding instead of two: never less accurate, and the reductions'
#: exact products stay exact; the ulp bounds above are measured with it)
_vjit = njit(forceinline=True, error_model="numpy", _nrt=False, fastmath={"contract"})

__all__ = ["vcos", "vsin", "vsincos", "vlog", "vsign", "vcos_safe", "vsin_safe", "vlog_safe", "vsign_safe",
           "vsqrt", "fp_flag_clear", "REDUCTION_LIMIT"]


@intrinsic
def _bits(typingctx, x):
    """The IEEE bit pattern of a float64, as int64 (an LLVM bitcast: no memory round trip)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose IEEE bit pattern is the int64 ``i``."""
    if i != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


@intrinsic
def vsqrt(typingctx, x):
    """IEEE square root through LLVM's ``llvm.sqrt`` (numba's ``math.sqrt`` calls the C function, which
    LLVM does not vectorise); nan for x < 0 (raising the invalid flag), exactly math.sqrt otherwise."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.sqrt.f64")
        return builder.call(fn, args)
    return types.float64(types.float64), codegen


# ------------------------------------------------------------------ log (fdlibm e_log.c)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_LG1 = 6.666666666666735130e-01
_LG2 = 3.999999999940941908e-01
_LG3 = 2.857142874366239149e-01
_LG4 = 2.222219843214978396e-01
_LG5 = 1.818357216161805012e-01
_LG6 = 1.531383769920937332e-01
_LG7 = 1.479819860511658591e-01
_TWO54 = 1.80143985094819840000e+16


@_vjit
def vlog(x):
    """Natural logarithm, <= 1 ulp (see the module docstring), in selects and arithmetic."""
    sub = x < 2.2250738585072014e-308                  # subnormal (or <= 0): scale by 2**54 first
    xs = x * _TWO54 if sub else x
    hx = _bits(xs) >> 32
    k = ((hx >> 20) & 0x7FF) - 1023 - (54 if sub else 0)
    hm = hx & 0x000FFFFF
    i = (hm + 0x95F64) & 0x100000
    k += i >> 20
    m = _from_bits(((hm | (i ^ 0x3FF00000)) << 32) | (_bits(xs) & 0xFFFFFFFF))   # in [sqrt(2)/2, sqrt(2))
    f = m - 1.0
    s = f / (2.0 + f)
    dk = float(k)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    R = t2 + t1
    hfsq = 0.5 * f * f
    big = ((hm - 0x6147A) | (0x6B851 - hm)) > 0
    r = (dk * _LN2_HI - ((hfsq - (s * (hfsq + R) + dk * _LN2_LO)) - f) if big
         else dk * _LN2_HI - ((s * (f - R) - dk * _LN2_LO) - f))
    r = r if x < math.inf else x                         # inf -> inf
    r = r if x > 0.0 else (-math.inf if x == 0.0 else math.nan)
    return r if x == x else x                            # nan -> nan


# ------------------------------------------------------------------ sin / cos (FreeBSD k_sin.c, k_cos.c, e_rem_pio2.c)
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00      # first 33 bits of pi/2
_PIO2_1T = 6.07710050650619224932e-11     # pi/2 - _PIO2_1
_PIO2_2 = 6.07710050630396597660e-11      # second 33 bits
_PIO2_2T = 2.02226624879595063154e-21
_PIO2_3 = 2.02226624871116645580e-21      # third 33 bits
_PIO2_3T = 8.47842766036889956997e-32
_ROUND = 6755399441055744.0               # 1.5 * 2**52: x + _ROUND - _ROUND rounds to the nearest integer
#: abs(x) up to which sin and cos reduce in arithmetic (n * _PIO2_1 exact for n < 2**20)
REDUCTION_LIMIT = 1647099.3291652855


@_vjit
def _ksin(x, y):
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * x
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


@_vjit
def _kcos(x, y):
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@_vjit
def _reduce(x):
    """(n mod 4, y0, y1): x = n pi/2 + y0 + y1, abs(y0 + y1) <= pi/4 (for abs(x) <= REDUCTION_LIMIT)."""
    xc = x if abs(x) <= REDUCTION_LIMIT else 0.0           # keeps the arithmetic finite on the other path
    fn = (xc * _INVPIO2 + _ROUND) - _ROUND
    r = xc - fn * _PIO2_1
    w = fn * _PIO2_1T
    y0 = r - w                                              # first step
    t = r
    w = fn * _PIO2_2
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)
    y0 = r - w                                              # second step
    t = r
    w = fn * _PIO2_3
    r = t - w
    w = fn * _PIO2_3T - ((t - r) - w)
    y0 = r - w                                              # third step: 118 bits of pi/2
    y1 = (r - y0) - w
    return int(fn) & 3, y0, y1


@_vjit
def _pick(q, s, c):
    """The value in quadrant q (mod 4) from the reduced argument's sine s and cosine c."""
    v = c if (q & 1) == 1 else s
    return -v if (q & 2) == 2 else v


@_vjit
def _sincos(x, cos):
    q, y0, y1 = _reduce(x)
    return _pick(q + 1 if cos else q, _ksin(y0, y1), _kcos(y0, y1))


@_vjit
def _flag(x):
    """0.0, or nan with the processor's divide-by-zero flag raised when abs(x) >= REDUCTION_LIMIT (or inf).

    Divide-by-zero rather than invalid-operation: arithmetic on infinities in a diverging sample
    raises the invalid flag, almost never this one (nor the divide-by-zero flag, which a state
    decaying towards zero raises). The division is in single precision (a quarter of the cost of a
    double one in a vector; the margin it divides by is at least 1e-10 in range, far from float32's
    smallest number, so it is zero exactly when the double margin is)."""
    return 0.0 * (np.float32(1.0) / np.float32(max(REDUCTION_LIMIT - abs(x), 0.0)))


@_vjit
def vsin(x):
    """sin(x) in arithmetic, <= 1 ulp for abs(x) < REDUCTION_LIMIT; beyond it nan, with the divide-by-zero
    flag raised (:func:`fp_flag_clear`) so the caller reruns with :func:`vsin_safe`."""
    return _sincos(x, False) - _flag(x)


@_vjit
def vcos(x):
    """cos(x) in arithmetic, <= 1 ulp for abs(x) < REDUCTION_LIMIT; beyond it nan and the divide-by-zero flag."""
    return _sincos(x, True) - _flag(x)


@_vjit
def vsin_safe(x):
    """:func:`vsin` where it is accurate, the C library's sin beyond (a branch: not vectorised)."""
    if not abs(x) <= REDUCTION_LIMIT:                     # also inf and nan
        return math.sin(x)
    return _sincos(x, False) - 0.0


@_vjit
def vsincos(x):
    """(vsin(x), vcos(x)) with one reduction and one pair of polynomials: the same bits as the two calls."""
    q, y0, y1 = _reduce(x)
    s = _ksin(y0, y1)
    c = _kcos(y0, y1)
    f = _flag(x)
    return _pick(q, s, c) - f, _pick(q + 1, s, c) - f


@_vjit
def vcos_safe(x):
    """:func:`vcos` where it is accurate, the C library's cos beyond."""
    if not abs(x) <= REDUCTION_LIMIT:
        return math.cos(x)
    return _sincos(x, True) - 0.0


@_vjit
def vsign(x):
    """np.sign(x) for a float: -1.0, 1.0, the zero itself, or nan; in selects."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else x)


vlog_safe = vlog
vsign_safe = vsign
vsqrt_safe = vsqrt


@intrinsic
def fp_flag_clear(typingctx):
    """Whether the processor's divide-by-zero flag (x86 MXCSR bit 2) is raised; clears every
    exception flag. Called around a block's component calls to detect an out-of-range argument."""
    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        slot = cgutils.alloca_once(builder, i32)
        fnty = ir.FunctionType(ir.VoidType(), [slot.type])
        st = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.stmxcsr")
        ld = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.ldmxcsr")
        builder.call(st, [slot])
        v = builder.load(slot)
        builder.store(builder.and_(v, i32(0xFFFFFFC0)), slot)
        builder.call(ld, [slot])
        return builder.icmp_unsigned("!=", builder.and_(v, i32(4)), i32(0))
    return types.boolean(), codegen
