"""Elementary functions in plain arithmetic, so that LLVM vectorises the loops that call them.

numba lowers ``math.cos``, ``math.sin`` and ``math.log`` to calls into the C math library, one
value at a time; a loop over the samples of a block that calls them is not vectorised (the
llvmlite wheels have no vector math library). The functions here are straight-line arithmetic
on the IEEE bit pattern (no branches in the common path, selects instead), adapted from SLEEF
(sine and cosine of the component code; Boost licence) and fdlibm/FreeBSD msun (the logarithm and
the noise's sine-cosine pair; Sun Microsystems, freely redistributable), so a block of 8 samples
runs them in one 512-bit register.

Accuracy (tested over the whole double range in ``tests/test_blocked.py`` against the long-double
C library, whose error is below 1e-3 ulp of a double):

* :func:`vlog`: at most 1 ulp for every finite x > 0 (subnormals included); log(0) = -inf,
  log(x < 0) = nan, log(inf) = inf, log(nan) = nan.
* :func:`vsin`, :func:`vcos` (the component code's): at most 2 ulp (1.71 measured) for abs(x) <
  2**20 (REDUCTION_LIMIT), SLEEF's 3.5-ulp-class kernels (a four-part reduction by pi in fused
  multiply-adds, one degree-19 polynomial); beyond the limit they return nan and raise the
  overflow and invalid-operation flags (:func:`fp_flag_clear` asks for both), and
  :func:`vsin_safe`, :func:`vcos_safe` (the same arithmetic in range) return the C library's value
  there (a branch that is not vectorised); inf and nan give nan.
* :func:`vsin_small`, :func:`vcos_small`: the same bits as :func:`vsin`, :func:`vcos` for abs(x) <=
  SMALL_LIMIT (3.0 rad), without the reduction's quotient: there it is 0 or -1 for the cosine and
  0 or +-1 for the sine, so ``x - (q + 1/2) pi`` is ``pi/2 - abs(x)`` summed in the same four parts
  (plain additions that round as the fused multiply-adds with n = +-1 do). About half the
  instructions and the latency of a cosine; beyond the limit nan and the overflow flag. The
  generated blocked loop runs the plant's derivative and the law's step with them first and a
  period whose angles leave +-3 rad again with the ones above (the same bits wherever both are
  defined).
* :func:`vsincos`: sine and cosine together, at most 2 ulp (1.5 measured), fdlibm's kernels (a
  three-part reduction by pi/2, both polynomials, in plain arithmetic as fdlibm writes them: no
  fused multiply-adds).
* :func:`vlog_u01`, :func:`vsincos_turn` (the noise generator's): :func:`vlog`'s and :func:`vsincos`'s bits on
  its arguments (a uniform draw in [2**-53, 1]; 2 pi times one), without the selects of special cases that
  cannot occur there (tested on those domains).
* :func:`vsign`: exactly ``np.sign`` (-1.0, 0.0 with the sign of a zero argument, 1.0, nan).

Every result depends on its argument alone, never on the lane or block it runs in, so a sample
gives the same bits alone, in a block of 32 or in a batch of any size. They compile without
fast-math: every fused multiply-add is explicit (:func:`_fma`, ``llvm.fma``: the sine-cosine
polynomial, the reduction by pi, the logarithm's polynomial) and nothing else of fast-math is used
(no contraction, no reassociation), so the bits are those of the IEEE operations as written, in
numba and in C alike (:mod:`.cvmath` translates this module's Python to C with :mod:`robustctl.codegen.c`).
"""
import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.extending import intrinsic

#: how every function here compiles: inlined, no zero-division checks, and no fast-math at all (no
#: contraction of mul + add either: each fused multiply-add is an explicit :func:`_fma`, so every
#: rounding is the one written here and its C translation (:mod:`.cvmath`) gives the same bits; the ulp bounds above are
#: measured so)
_vjit = njit(forceinline=True, error_model="numpy", _nrt=False)

__all__ = ["vcos", "vsin", "vsincos", "vsincos_turn", "vlog", "vlog_u01", "vsign", "vcos_safe", "vsin_safe",
           "vlog_safe", "vsign_safe", "vsqrt", "fp_flag_clear", "REDUCTION_LIMIT", "vcos_small", "vsin_small", "SMALL_LIMIT"]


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


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c with one rounding (``llvm.fma``: one instruction where the processor has FMA)."""
    if not (a == b == c == types.float64):
        return None

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * 3)
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        return builder.call(fn, args)
    return types.float64(types.float64, types.float64, types.float64), codegen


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
def _log_core(xs, ks):
    """fdlibm's log of a positive normal finite ``xs`` whose true argument is ``xs * 2**-ks`` (ks: 0, or 54 for
    a subnormal scaled up): the reduction to [sqrt(2)/2, sqrt(2)), the polynomials, the reconstruction."""
    hx = _bits(xs) >> 32
    k = ((hx >> 20) & 0x7FF) - 1023 - ks
    hm = hx & 0x000FFFFF
    i = (hm + 0x95F64) & 0x100000
    k += i >> 20
    m = _from_bits(((hm | (i ^ 0x3FF00000)) << 32) | (_bits(xs) & 0xFFFFFFFF))   # in [sqrt(2)/2, sqrt(2))
    f = m - 1.0
    s = f / (2.0 + f)
    dk = float(k)
    z = s * s
    w = z * z
    t1 = w * _fma(w, _fma(w, _LG6, _LG4), _LG2)                         # the polynomials in fused multiply-adds
    t2 = z * _fma(w, _fma(w, _fma(w, _LG7, _LG5), _LG3), _LG1)
    R = t2 + t1
    hfsq = 0.5 * f * f
    big = ((hm - 0x6147A) | (0x6B851 - hm)) > 0
    return (dk * _LN2_HI - ((hfsq - (s * (hfsq + R) + dk * _LN2_LO)) - f) if big
            else dk * _LN2_HI - ((s * (f - R) - dk * _LN2_LO) - f))


@_vjit
def vlog(x):
    """Natural logarithm, <= 1 ulp (see the module docstring), in selects and arithmetic."""
    sub = x < 2.2250738585072014e-308                  # subnormal (or <= 0): scale by 2**54 first
    r = _log_core(x * _TWO54 if sub else x, 54 if sub else 0)
    r = r if x < math.inf else x                         # inf -> inf
    r = r if x > 0.0 else (-math.inf if x == 0.0 else math.nan)
    return r if x == x else x                            # nan -> nan


@_vjit
def vlog_u01(a):
    """:func:`vlog`'s value for the noise generator's uniform draws, a in [2**-53, 1] (positive, normal and
    finite): the same arithmetic without the selects of the special cases, which never apply there."""
    return _log_core(a, 0)


# ------------------------------------------------------------------ sin / cos of the component code (SLEEF's u35 kernels)
#: pi in four parts (SLEEF's PI_A .. PI_D: the first three end in 28 zero bits, so q * part is exact
#: for q < 2**28) and the minimax coefficients of sin on [-pi/2, pi/2] (SLEEF 3.x, Boost licence)
_PI_A = 3.1415926218032836914
_PI_B = 3.1786509424591713469e-08
_PI_C = 1.2246467864107188502e-16
_PI_D = 1.2736634327021899816e-24
_M_1_PI = 0.318309886183790671537767526745028724
_P1 = -0.166666666666666657414808
_P2 = 0.00833333333333332974823815
_P3 = -0.000198412698412696162806809
_P4 = 2.75573192239198747630416e-06
_P5 = -2.50521083763502045810755e-08
_P6 = 1.60590430605664501629054e-10
_P7 = -7.64712219118158833288484e-13
_P8 = 2.81009972710863200091251e-15
_P9 = -7.97255955009037868891952e-18
_ROUND = 6755399441055744.0               # 1.5 * 2**52: x + _ROUND - _ROUND rounds to the nearest integer
#: abs(x) below which sin and cos reduce in arithmetic (2**20: every reduction here is exact far beyond)
REDUCTION_LIMIT = 1048576.0
#: abs(x) * _OVERFLOW overflows (raising the processor's overflow flag) exactly when abs(x) >= REDUCTION_LIMIT
_OVERFLOW = 2.0 ** 1004


@_vjit
def _sin_poly(d):
    """sin(d) for abs(d) <= pi/2 (a little beyond is fine): SLEEF's degree-19 odd polynomial, Estrin's scheme,
    every ``a * s + b`` a fused multiply-add (SLEEF's ``mla``)."""
    s = d * d
    s2 = s * s
    s4 = s2 * s2
    u = _fma(_fma(_fma(_fma(_P9, s, _P8), s2, _fma(_P7, s, _P6)), s4,
                  _fma(_fma(_P5, s, _P4), s2, _fma(_P3, s, _P2))), s, _P1)
    return _fma(s, u * d, d)


@_vjit
def _range_flag(x):
    """A signed zero, or nan with the overflow flag raised when abs(x) >= REDUCTION_LIMIT (nan for inf and nan).

    The overflow flag and, from 0 * inf, the invalid-operation flag: :func:`fp_flag_clear` asks for
    both, rather than divide-by-zero (a component's own division by zero, or that of a branch LLVM
    vectorises for lanes that skip it) or either alone (a component's overflow to inf that it then
    divides by; arithmetic on the infinities of a diverging sample, which is stopped at the
    divergence limit long before anything reaches 1e308). A multiply, where a division cost as much
    as the whole cosine."""
    return 0.0 * (x * _OVERFLOW)


@_vjit
def _odd_reduced(x, half, flip):
    """(-1)**(q + flip) (x - (q + half) pi) for the nearest integer q to x / pi - half (half 0 or 0.5): a four-part
    reduction in fused multiply-adds, exact for abs(x) < 2**27 (q pi's parts are exact products), and
    the sign from q's last bit, read off the rounding sum (no conversion to an integer). Beyond the
    range it is meaningless but finite or nan, and the caller's flag asks for the safe variant."""
    t = _fma(x, _M_1_PI, -half) + _ROUND                     # q + 1.5 * 2**52: q in the low bits
    q = t - _ROUND
    n = 2.0 * q + 2.0 * half                                 # 2 (q + half), an integer
    d = _fma(n, -0.5 * _PI_A, x)
    d = _fma(n, -0.5 * _PI_B, d)
    d = _fma(n, -0.5 * _PI_C, d)
    d = _fma(n, -0.5 * _PI_D, d)
    return _from_bits(_bits(d) ^ (((_bits(t) ^ flip) & 1) << 63))    # (-1)**(q + flip) d


@_vjit
def _cos_in_range(x):
    return _sin_poly(_odd_reduced(x, 0.5, 1))               # cos(x) = (-1)**(q + 1) sin(x - (q + 1/2) pi)


@_vjit
def _sin_in_range(x):
    r = _sin_poly(_odd_reduced(x, 0.0, 0))                  # sin(x) = (-1)**q sin(x - q pi)
    return x if x == 0.0 else r                             # sin(-0.0) = -0.0 (the polynomial gives +0.0)


@_vjit
def vsin(x):
    """sin(x) in arithmetic, <= 2 ulp for abs(x) < REDUCTION_LIMIT; beyond it nan, with the overflow
    flag raised (:func:`fp_flag_clear`) so the caller reruns with :func:`vsin_safe`."""
    return _sin_in_range(x) + _range_flag(x)


@_vjit
def vcos(x):
    """cos(x) in arithmetic, <= 2 ulp for abs(x) < REDUCTION_LIMIT; beyond it nan and the overflow flag."""
    return _cos_in_range(x) + _range_flag(x)


#: abs(x) up to which :func:`vsin_small` and :func:`vcos_small` hold (their formulas hold to about 3.09)
SMALL_LIMIT = 3.0
#: the largest double whose product with SMALL_LIMIT is finite: abs(x) * _SMALL_OVERFLOW overflows for
#: abs(x) > SMALL_LIMIT (from one ulp above it; exactly 3.0 and below never)
_SMALL_OVERFLOW = float.fromhex("0x1.5555555555554p+1022")


@_vjit
def _small_flag(x):
    """A zero of x's sign (as :func:`_range_flag`), or nan with the overflow flag raised when abs(x) >
    SMALL_LIMIT (nan for inf and nan)."""
    return 0.0 * (x * _SMALL_OVERFLOW)


@_vjit
def vcos_small(x):
    """:func:`vcos`'s bits for abs(x) <= SMALL_LIMIT, about half its work; beyond it nan and the overflow flag.

    There :func:`_odd_reduced` has q = 0 (x >= 0) or q = -1 (x < 0), so n = 2q + 1 = +-1 and its
    fused multiply-adds are the exact sums x -+ PI_A/2 ... rounded once each; with the sign it applies,
    the reduced argument is pi/2 - abs(x) summed in the same order, which rounds the same
    (rounding is symmetric in sign)."""
    d = 0.5 * _PI_A - abs(x)
    d = d + 0.5 * _PI_B
    d = d + 0.5 * _PI_C
    d = d + 0.5 * _PI_D
    return _sin_poly(d) + _small_flag(x)


@_vjit
def vsin_small(x):
    """:func:`vsin`'s bits for abs(x) <= SMALL_LIMIT, about half its work; beyond it nan and the overflow flag.

    There :func:`_odd_reduced` has q = 0 (abs(x) / pi rounded to a double at most 1/2: the reduction's
    rounding sum takes ties to even) and the reduced argument is x itself, or q = +-1 and it is
    x -+ pi, whose sign flip gives copysign(pi - abs(x), x) summed in the same four parts."""
    a = abs(x)
    e = _PI_A - a
    e = e + _PI_B
    e = e + _PI_C
    e = e + _PI_D
    d = math.copysign(e, x) if a * _M_1_PI > 0.5 else x
    r = _sin_poly(d)
    return (x if x == 0.0 else r) + _small_flag(x)          # sin(-0.0) = -0.0 (the polynomial gives +0.0)


@_vjit
def vsin_safe(x):
    """:func:`vsin` where it is accurate, the C library's sin beyond (a branch: not vectorised)."""
    if not abs(x) < REDUCTION_LIMIT:                      # also inf and nan
        return math.sin(x)
    return _sin_in_range(x)                               # the fast variant's bits in range (its flag adds a zero of x's sign)


@_vjit
def vcos_safe(x):
    """:func:`vcos` where it is accurate, the C library's cos beyond."""
    if not abs(x) < REDUCTION_LIMIT:
        return math.cos(x)
    return _cos_in_range(x)


# ------------------------------------------------------------------ sine and cosine together, for the noise (FreeBSD k_sin.c, k_cos.c, e_rem_pio2.c)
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
def _reduce(xc):
    """(n mod 4, y0, y1): xc = n pi/2 + y0 + y1, abs(y0 + y1) <= pi/4, for abs(xc) < REDUCTION_LIMIT."""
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
def _sincos_in_range(xc):
    """(sin(xc), cos(xc)) for abs(xc) < REDUCTION_LIMIT: one reduction and fdlibm's pair of polynomials."""
    q, y0, y1 = _reduce(xc)
    s = _ksin(y0, y1)
    c = _kcos(y0, y1)
    return _pick(q, s, c), _pick(q + 1, s, c)


@_vjit
def vsincos(x):
    """(sin(x), cos(x)), <= 2 ulp (1.5 measured) for abs(x) < REDUCTION_LIMIT, with one reduction and
    one pair of polynomials (fdlibm's); beyond it nan and the overflow flag. fdlibm's operations as
    written, without fused multiply-adds."""
    s, c = _sincos_in_range(x if abs(x) < REDUCTION_LIMIT else 0.0)     # finite arithmetic on the other path
    f = _range_flag(x)                                      # +0.0 for x >= 0: x - 0.0 is x
    return s - f, c - f


@_vjit
def vsincos_turn(x):
    """:func:`vsincos`'s value for the noise generator's angles, x in [0, 2 pi] (2 pi times a uniform draw):
    there the range select keeps x and the range flag is +0.0 (v - 0.0 is v for every v), so both are left out."""
    return _sincos_in_range(x)


@_vjit
def vsign(x):
    """np.sign(x) for a float: -1.0, 1.0, the zero itself, or nan; in selects."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else x)


vlog_safe = vlog
vsign_safe = vsign
vsqrt_safe = vsqrt


@intrinsic
def fp_flag_clear(typingctx):
    """Whether the processor's overflow and invalid-operation flags (x86 MXCSR bits 3 and 0) are both
    raised; where either is, clears every exception flag (writing MXCSR costs more than a cosine, and
    only these two are ever tested). Called around a block's component calls to detect an
    out-of-range argument of sin or cos, which raises both (:func:`_range_flag`: an overflow, then
    0 * inf). Either alone is ordinary arithmetic a component may do: a law's cosh(x) ** 2 that
    overflows to inf and divides (the cart-pole law of Chapter 3 on a cart that runs away), or
    arithmetic on the infinities of a diverging sample."""
    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        slot = cgutils.alloca_once(builder, i32)
        fnty = ir.FunctionType(ir.VoidType(), [slot.type])
        st = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.stmxcsr")
        ld = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.ldmxcsr")
        builder.call(st, [slot])
        v = builder.load(slot)
        with builder.if_then(builder.icmp_unsigned("!=", builder.and_(v, i32(9)), i32(0)), likely=False):
            builder.store(builder.and_(v, i32(0xFFFFFFC0)), slot)       # ldmxcsr is slow: only where needed
            builder.call(ld, [slot])
        return builder.icmp_unsigned("==", builder.and_(v, i32(9)), i32(9))
    return types.boolean(), codegen
