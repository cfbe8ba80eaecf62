"""vmath in C: :mod:`.vmath`'s Python translated by :mod:`robustctl.codegen.c`, giving the same bits.

:func:`source` is C code (``static inline`` functions, for a kernel built by gcc): vmath's public functions
(``rc_vcos``, ``rc_vsin``, ``rc_vcos_small``, ``rc_vsin_small``, ``rc_vlog``, ``rc_vlog_u01``, ``rc_vsign``,
``rc_vcos_safe``, ``rc_vsin_safe``, ``rc_vsincos(x, &s, &c)``, ``rc_vsincos_turn(x, &s, &c)``) and every helper
they call, translated from their Python source by the translator of the components and of ``robustctl
codegen``, with :data:`PRELUDE`, the C of vmath's numba intrinsics (``_bits``, ``_from_bits``, ``_fma``,
``vsqrt``, ``fp_flag_clear``), which have no Python source. vmath is the one definition: an edit there is an
edit here, and ``tests/test_cvmath.py`` checks the two bit for bit on millions of arguments and every edge.

The translation keeps vmath's meaning: every ``_fma`` is ``fma()``, every other multiply, add, divide and
comparison is the same IEEE operation on the same operands in the same order (the translator writes each as
Python groups it), the bit casts are ``memcpy`` (one move, or nothing, once compiled), the integer bit
operations are int64's (``<<`` on the unsigned bits, so a bit shifted into the sign wraps as numba's does), and
a conditional expression is a select whose arms are both computed (``rc_selr(c, a, b)``, as LLVM's selects
compute them), so gcc if-converts and vectorises a loop that calls these functions (``Translator(selects=True,
inline=True)``; an arm there may only compute: no array read and no call but ``abs``, ``math.copysign`` and the
intrinsics, and a test is taken by its truth). vmath compiles with no fast-math at all, so its bits are those of the operations as written,
and so are these.

Compile the code with ``-ffp-contract=off`` (gcc's default in its GNU modes is ``fast``, which fuses a * b + c
wherever it likes and changes bits; ``-std=c99`` implies ``off``) and never with ``-ffast-math`` or any of its
parts (``-fassociative-math``, ``-ffinite-math-only``, ``-fno-signed-zeros``, ``-fno-trapping-math``): the
range flag ``0.0 * (x * 2**1004)`` must be computed, and gcc keeps it only under the default
``-ftrapping-math``. ``-fno-math-errno`` lets ``sqrt`` be the instruction; ``-O3 -march=native`` (FMA in
hardware) makes ``fma()`` one instruction and vectorises. The only calls are ``fma``, ``sqrt``, ``fabs`` and
``copysign`` (instructions), except in the ``_safe`` variants, which call the C library's ``sin`` and ``cos``
beyond REDUCTION_LIMIT exactly as vmath's do (a branch: not vectorised), and ``rc_fp_flag_clear``.

``rc_fp_flag_clear()`` is ``vmath.fp_flag_clear``: whether the overflow and the invalid-operation flags are
both raised, then, where either is, every exception flag cleared, read and written in the SSE control and
status register MXCSR as vmath does (``stmxcsr``/``ldmxcsr``: gcc treats both as volatile, so no memory access
moves across them; ``<fenv.h>``'s functions also save and restore the x87 environment and made the flag checks
half of the blocked kernel's time). The flag-raising arithmetic of a function here feeds its result, which the
caller stores before the check, so it cannot be sunk past it, nor can the loads of the arguments that follow a
clear be hoisted above it. Nothing here uses the x87 unit.
"""
import functools

#: C of vmath's numba intrinsics, which have no Python source to translate
PRELUDE = r"""
/* robustctl.engine.vmath in C: translated from its Python source (robustctl/engine/cvmath.py).
   Compile with -ffp-contract=off, never -ffast-math. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <xmmintrin.h>

static inline int64_t rc__bits(double x) { int64_t i; memcpy(&i, &x, sizeof i); return i; }
static inline double rc__from_bits(int64_t i) { double x; memcpy(&x, &i, sizeof x); return x; }
static inline double rc_vsqrt(double x) { return sqrt(x); }

/* vmath.fp_flag_clear: overflow (bit 3) and invalid (bit 0) both raised? then clear every flag (MXCSR) */
static inline int rc_fp_flag_clear(void)
{
    unsigned int v = _mm_getcsr();
    if (v & 9u) _mm_setcsr(v & 0xFFFFFFC0u);   /* only where either flag it tests is up: ldmxcsr is slow */
    return (v & 9u) == 9u;
}
"""

#: vmath's functions with Python source that the C build calls, by their C names
PUBLIC = ("vcos", "vsin", "vcos_small", "vsin_small", "vcos_safe", "vsin_safe", "vlog", "vlog_u01", "vsign",
          "vsincos", "vsincos_turn")


def translator():
    """A new :class:`robustctl.codegen.c.Translator` with vmath's :data:`PUBLIC` functions translated (``rc_<name>``):
    vmath's options (selects, inline functions, the intrinsics of :data:`PRELUDE` as externs). Functions translated
    with it after that call vmath's by those names (the blocked kernel's noise generator)."""
    from ..codegen.c import INT, REAL, Translator
    from . import vmath
    tr = Translator("float64", integer="long long", length="long long", selects=True, inline=True,
                    externs={"_bits": ("rc__bits", INT), "_from_bits": ("rc__from_bits", REAL),
                             "_fma": ("fma", REAL), "vsqrt": ("sqrt", REAL),
                             "fp_flag_clear": ("rc_fp_flag_clear", INT)})
    for name in PUBLIC:
        tr.function(getattr(vmath, name), (REAL,), name=f"rc_{name}")
    return tr


@functools.cache
def source() -> str:
    """The C99 source: :data:`PRELUDE` and vmath's :data:`PUBLIC` functions (``rc_<name>``), translated."""
    return PRELUDE + "\n" + translator().source() + "\n"
