"""C99 code generation for a controller's ``init`` and ``step``, from the same Python source numba compiles.

The slot functions of a controller (``type(law).slot_function("init")``, ``"step"``: plain Python
functions or numba dispatchers) and every helper they call are parsed with :mod:`ast` and
translated statement by statement: scalars become ``double`` (or ``float``) and ``int`` by a
small type inference, arrays are pointers with a length (``a.shape[0]`` becomes ``a_len``),
slices ``a[i:j]`` become ``a + i``, ``np.empty(n)`` a local array, ``x.reshape((n, m))`` a
strided view, ``math.*`` the C library.

The controller's parameter record (:meth:`~robustctl.component.Declared.record_dtype`, a NumPy
structured dtype with ``align=True``) becomes a named C ``struct`` with the same fields in the same
order (nested structs for nested :class:`~robustctl.component.Params` such as ``nominal``,
``double k1[4]`` for vectors, ``double K[2][3]`` for matrices; in float64 its layout is the
record's: same size, same offsets) and a ``static const`` instance initialised by field name. The
record is read by name: ``c.k1[j]`` -> ``c->k1[j]``, ``c.nominal.m`` -> ``c->nominal.m``,
``c.K[i, j]`` -> ``c->K[i][j]``, ``c.k1.shape[0]`` -> its known length; a vector field (or a matrix
row ``c.K[i]``) passed to a helper is an array with its known length, a nested record a pointer;
members of the enumerations of the record (``Switching.SAT``) are ``enum`` constants of the
header. The state is a struct; there is no dynamic memory and nothing beyond ``math.h``. What
the translator does not know (a construct outside that subset) is an error naming the function,
its line and its file, never silently wrong code.

Python's (numba's) meaning is kept: ``max``/``min`` keep the first argument unless the second is
strictly greater/smaller, ``np.sign`` returns its argument for 0, -0.0 and NaN, integer ``abs``
is inlined, ``math.floor``/``ceil`` give no -0.0, ``a, b = b, a`` reads every value first, a
negative literal index counts from the end, a ``range`` reads its bounds once, powers are computed as
numba's code computes them (integer exponents by squaring; LLVM's rewrites of a constant-operand
``pow``), ``and``/``or`` of non-boolean values give an operand's value, integer ``//`` and ``%``
floor as Python's (a helper unless the left operand is provably non-negative and the right one a
positive literal; a zero divisor gives 0, noted in ``rc_zerodiv`` in the C loop), ``np.uint64``
values wrap as numba's, signed integers take ``& | ^`` and shifts by a literal below their width (``<<`` on the
unsigned bits, wrapping as numba's int64), and a helper may ``return a, b`` (through pointers in C), taken
apart by ``a, b = helper(...)`` or returned on. For vmath's C build (:mod:`robustctl.engine.cvmath`):
conditional expressions as selects whose arms are both computed, as LLVM's are (``selects``), inline
functions (``inline``) and numba intrinsics as typed externs. For the C loop (:mod:`robustctl.engine.cloop`, which translates the engine's own
loop with it) also: 2-D array parameters (``ARRAY2``), integer parameters the caller guarantees >= 0 or
> 0 (``NONNEG_INT``, ``POS_INT``: ``%`` by them is C's), calls of the loop's C functions by name
(:attr:`Translator.externs`) and, in the loop's own functions (:attr:`Translator.try_modules`),
``try: ... except Exception:``, whose body tests ``rc_zerodiv`` after each statement that may divide by
zero and jumps to the handler. Unlike numba's exception, the statement that divided completes first (its
division giving 0), so the loop's handlers set every output such a statement leaves; a component's own
``try`` is refused (it runs on numba), and hardware code refuses ``try`` (C has no exceptions). Refused: ``//`` and ``%`` on reals, a uint64 mixed with another type
(numba computes that in float64), a ``range`` step other than a positive integer literal, ``int **
int`` with an exponent other than a non-negative literal, chained assignment, a shift by a computed count, a bit
operation of a real, the result of a function returning several values used other than as ``a, b = f(...)``.
``tests/test_codegen_corpus.py`` compiles each construct with gcc and compares it with numba and
Python on edge inputs.
"""
from __future__ import annotations

import ast
import enum
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ..engine.linker import names_of, source_of
from ..errors import RobustCtlError

INT, REAL, ARRAY = "int", "real", "array"
_BIT_SYMBOL = {ast.BitAnd: "&", ast.BitOr: "|", ast.BitXor: "^"}
_BIT_OPS = (ast.BitAnd, ast.BitOr, ast.BitXor, ast.LShift, ast.RShift)
#: numba's uint64 (``np.uint64(...)``, a global ``np.uint64`` constant): wrapping arithmetic and bit operations
U64 = "u64"
#: a parameter kind only: a C-contiguous 2-D float64 array, passed as pointer, element count and column count
ARRAY2 = "array2"
#: parameter kinds only: an integer the caller guarantees is >= 0 / > 0 (the C loop's period index, its delay, its
#: noise hold), so ``//`` and ``%`` by it need no floor correction
NONNEG_INT, POS_INT = "int>=0", "int>0"
#: the scalar kinds (a C local of :meth:`Translator.ctype`)
SCALARS = (INT, REAL, U64)
MATH1 = {"sin", "cos", "tan", "tanh", "cosh", "sinh", "exp", "log", "sqrt", "atan", "asin", "acos", "floor", "ceil",
         "fabs", "log10", "log1p", "expm1"}
MATH2 = {"atan2", "copysign", "hypot", "pow"}
#: small C helpers the translation calls (each argument evaluated once, Python's semantics):
#: max/min keep the first argument unless the second is strictly greater / smaller (so NaN and
#: -0.0 behave as in Python and numba), sign returns the argument itself for 0, -0.0 and NaN (as
#: numba's np.sign), integer abs needs no <stdlib.h>
HELPERS = {
    # selects (Translator.selects): the test an integer of the lanes' width (an int, narrowed to a bool, is not
    # vectorised by gcc 12)
    "selr": "static inline {R} rc_selr({I} c, {R} a, {R} b) {{ return c ? a : b; }}",
    "seli": "static inline {I} rc_seli({I} c, {I} a, {I} b) {{ return c ? a : b; }}",
    "selu": "static inline uint64_t rc_selu({I} c, uint64_t a, uint64_t b) {{ return c ? a : b; }}",
    "rmax": "static {R} rc_rmax({R} a, {R} b) {{ return b > a ? b : a; }}",
    "rmin": "static {R} rc_rmin({R} a, {R} b) {{ return b < a ? b : a; }}",
    "imax": "static {I} rc_imax({I} a, {I} b) {{ return b > a ? b : a; }}",
    "imin": "static {I} rc_imin({I} a, {I} b) {{ return b < a ? b : a; }}",
    "iabs": "static {I} rc_iabs({I} a) {{ return a < 0 ? -a : a; }}",
    "rsign": "static {R} rc_rsign({R} a) {{ return a > 0 ? ({R})1 : (a < 0 ? ({R})-1 : a); }}",
    "isign": "static {I} rc_isign({I} a) {{ return (a > 0) - (a < 0); }}",
    # a real to an integer power as numba computes it (exponentiation by squaring, 1/r for a negative
    # exponent; pow beyond 2**16), not the C library's pow, which differs in the last bit
    "powi": ("static {R} rc_powi({R} a, long long b) {{ {R} r = ({R})1; "
             "unsigned long long e = b < 0 ? 0ULL - (unsigned long long)b : (unsigned long long)b; "
             "if (e > 0x10000) return {pow}(a, ({R})b); "
             "while (e != 0) {{ if (e & 1) r *= a; e >>= 1; a *= a; }} "
             "if (b < 0) {{ {zerodiv_r}return ({R})1 / r; }} return r; }}"),
    # a division that notes a zero divisor where numba raises ZeroDivisionError (the C loop stops the sample after
    # the component's call, as numba's exception does) and gives 0 there, so the rest of the call, whose results
    # are discarded, computes no index from an infinity
    "div": "static {R} rc_div({R} a, {R} b) {{ if (b == ({R})0) {{ rc_zerodiv = 1; return ({R})0; }} return a / b; }}",
    # pow(a, 0.5) as LLVM rewrites it in numba's code (sqrt, with pow's answers for -0.0 and -inf)
    "pow_half": "static {R} rc_pow_half({R} a) {{ return a == -INFINITY ? INFINITY : {fabs}({sqrt}(a)); }}",
    # Python's (numba's) integer // and % for a divisor not known to be a positive literal: floored, the
    # remainder of the divisor's sign; a zero divisor (numba raises ZeroDivisionError) gives 0, noted in
    # rc_zerodiv in the C loop; -1 is answered without dividing (INT_MIN / -1 would trap; numba gives 0 there)
    "ifloordiv": ("static {I} rc_ifloordiv({I} a, {I} b) {{ {I} q; "
                  "if (b == 0) {{ {zerodiv_i}return 0; }} "
                  "if (b == -1) return a == ({I})(1ULL << (8 * sizeof({I}) - 1)) ? 0 : -a; "
                  "q = a / b; if (a % b != 0 && ((a < 0) != (b < 0))) q -= 1; return q; }}"),
    # Python's (numba's) index of a computed integer that may be negative: counted from the end
    "index": "static {I} rc_index({I} i, {I} n) {{ return i < 0 ? i + n : i; }}",
    "imod": ("static {I} rc_imod({I} a, {I} b) {{ {I} r; if (b == 0) {{ {zerodiv_i}return 0; }} if (b == -1) return 0; "
             "r = a % b; if (r != 0 && ((r < 0) != (b < 0))) r += b; return r; }}"),
}


_COMPARE = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}


def unary_or_compare(e, expr, fail) -> str:
    """C of a unary operation or a (chained) comparison, its operands rendered by ``expr``; ``fail(node,
    what)`` for an operator C has no form of (also the blocked kernel's translator, engine/cblocked.py)."""
    if isinstance(e, ast.UnaryOp):
        v = expr(e.operand)
        if isinstance(e.op, ast.USub):
            return f"(-{v})"
        if isinstance(e.op, ast.Not):
            return f"(!{v})"
        if isinstance(e.op, ast.UAdd):
            return v
        fail(e, "unary op")
    parts, left = [], e.left
    for op, right in zip(e.ops, e.comparators):
        if type(op) not in _COMPARE:
            fail(e, "comparison")
        parts.append(f"({expr(left)} {_COMPARE[type(op)]} {expr(right)})")
        left = right
    return "(" + " && ".join(parts) + ")"


def real_pow(a: str, b: str, cb, ce, const, mathf, helper) -> str:
    """C of ``a ** b`` on reals (``cb``, ``ce``: the base's and the exponent's value where they are constants)
    with LLVM's rewrites of a constant operand, as numba's code computes it (see :meth:`_FuncBody.pow`);
    ``const``, ``mathf``, ``helper``: the translator's literal, math-function and helper names."""
    if cb is not None and cb > 0.0 and cb != 1.0:
        m, n = math.frexp(cb)
        if m == 0.5 and n - 1 != 0:              # an exact power of two other than 1
            return f"{mathf('exp2')}(({b}) * {const(float(n - 1))})"
    if ce == 2.0:
        return f"(({a}) * ({a}))"
    if ce == -1.0:
        return f"({const(1.0)} / ({a}))"
    if ce == 0.5:
        return f"{helper('pow_half')}({a})"
    return f"{mathf('pow')}({a}, {b})"


class CodegenError(RobustCtlError):
    """A construct outside the translatable subset."""


@dataclass(frozen=True)
class Arr:
    """Kind of a record field that is an array of known shape (a vector ``(n,)`` or a matrix ``(r, c)``)."""

    shape: tuple


@dataclass(frozen=True)
class Rec:
    """Kind of a parameter record (a C struct ``ctype``): ``fields`` = ((name, INT | REAL | Arr | Rec), ...)."""

    ctype: str
    fields: tuple

    def field(self, name):
        for n, k in self.fields:
            if n == name:
                return k
        return None


def _py(fn):
    return getattr(fn, "py_func", fn)


def _int_literal(e):
    """The value of an integer literal (``3``, ``-3``), else None."""
    if isinstance(e, ast.UnaryOp) and isinstance(e.op, (ast.USub, ast.UAdd)):
        v = _int_literal(e.operand)
        return None if v is None else (-v if isinstance(e.op, ast.USub) else v)
    if isinstance(e, ast.Constant) and isinstance(e.value, int) and not isinstance(e.value, bool):
        return e.value
    return None


_FOLD = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
         ast.BitAnd: lambda a, b: a & b, ast.BitOr: lambda a, b: a | b, ast.BitXor: lambda a, b: a ^ b,
         ast.LShift: lambda a, b: a << b if 0 <= b <= 128 else None, ast.RShift: lambda a, b: a >> b if b >= 0 else None,
         ast.FloorDiv: lambda a, b: a // b if b else None, ast.Mod: lambda a, b: a % b if b else None}


def _folded_int(e):
    """The value CPython gives the integer expression ``e`` of literals alone (``3``, ``-3``, ``1 << 62``, ``a``
    literal ``2 * 3``): CPython folds such constants before numba sees them, so numba types the result (a
    uint64 beyond int64); else None."""
    v = _int_literal(e)
    if v is not None:
        return v
    if isinstance(e, ast.UnaryOp) and isinstance(e.op, (ast.USub, ast.UAdd, ast.Invert)):
        a = _folded_int(e.operand)
        return None if a is None else (-a if isinstance(e.op, ast.USub) else ~a if isinstance(e.op, ast.Invert) else a)
    if isinstance(e, ast.BinOp) and type(e.op) in _FOLD:
        a = _folded_int(e.left)
        b = None if a is None else _folded_int(e.right)        # stop at the first operand that is not a literal
        if b is not None:
            return _FOLD[type(e.op)](a, b)
    return None


def _boolean(e) -> bool:
    """``e`` is a truth value by its form (a comparison, ``not``, True/False, and/or of such): C's && and || give
    Python's value for it."""
    if isinstance(e, ast.Compare) or (isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.Not)):
        return True
    if isinstance(e, ast.Call) and isinstance(e.func, ast.Attribute) and isinstance(e.func.value, ast.Name) and \
            e.func.value.id == "math" and e.func.attr in ("isfinite", "isnan", "isinf"):
        return True                                     # a bool (C's test is `!= 0`)
    if isinstance(e, ast.Constant):
        return isinstance(e.value, bool)
    if isinstance(e, ast.BoolOp):
        return all(_boolean(v) for v in e.values)
    return False


def _bound(t) -> set:
    """The names an assignment to target ``t`` binds: ``a``, ``a, b``, ``*a``; none of an element or attribute
    (``out[n - 1] = ...`` rebinds neither ``out`` nor ``n``)."""
    if isinstance(t, ast.Name):
        return {t.id}
    if isinstance(t, (ast.Tuple, ast.List)):
        return set().union(*map(_bound, t.elts))
    if isinstance(t, ast.Starred):
        return _bound(t.value)
    return set()


def _simple(e) -> bool:
    """``e`` calls nothing, so reading it twice costs nothing and changes nothing."""
    return not any(isinstance(n, ast.Call) for n in ast.walk(e))


def _is_enum_class(g) -> bool:
    return isinstance(g, type) and issubclass(g, enum.IntEnum)


def _source(py) -> str:
    """The dedented source of the Python function ``py``, read once per function and checked against the code the
    process runs (:func:`robustctl.engine.linker.source_of`); :class:`CodegenError` where there is none to
    translate (stdin, ``exec``, a file edited after the function was defined)."""
    try:
        return source_of(py)
    except (OSError, TypeError) as exc:
        where = getattr(getattr(py, "__code__", None), "co_filename", "?")
        raise CodegenError(f"{getattr(py, '__qualname__', py)} (in {where}): no Python source to translate "
                           f"({exc})") from None


@functools.lru_cache(maxsize=None)
def _returns_value(py) -> bool:
    """Whether the Python function ``py`` returns a value (parsed once per function)."""
    tree = ast.parse(_source(py)).body[0]
    return any(isinstance(n, ast.Return) and n.value is not None for n in ast.walk(tree))


@dataclass(frozen=True)
class _Extern:
    """A call of a C function of the including file (:attr:`Translator.externs`); ``kind``: what it returns where
    it is used as a value (None: a statement only)."""

    cname: str
    kind: str | None = None


@dataclass
class _Func:
    name: str          # C name
    sig: tuple         # kinds of the parameters
    text: str = ""
    ret: str = "void"
    outs: tuple = ()   # the kinds it returns through pointers (``return a, b``)


@dataclass
class Translator:
    precision: str = "float64"
    #: numba raises ZeroDivisionError where a real division (or a negative integer power) divides by zero:
    #: True notes it in the flag ``rc_zerodiv`` (declared by the file that includes the translation: the C
    #: loop, :mod:`robustctl.engine.cloop`, which stops the sample after the call) and gives 0 there; False
    #: (hardware) divides as C does (inf or NaN)
    zero_division: bool = False
    #: the C type of an integer scalar: ``int`` for hardware; the C loop's ``long long``, numba's int64
    integer: str = "int"
    #: the C type of an array's length and column count parameters
    length: str = "int"
    funcs: dict = field(default_factory=dict)       # (py function, sig) -> _Func
    order: list = field(default_factory=list)
    enums: dict = field(default_factory=dict)       # IntEnum class -> C prefix of its constants
    #: module-level names a translated function may call that are C functions of the including file (the C loop's
    #: component entries; vmath's intrinsics): name -> C name, or (C name, the kind it returns); arrays are passed
    #: as pointers only, records as pointers
    externs: dict = field(default_factory=dict)
    #: conditional expressions as selects (``rc_selr(c, a, b)``): both arms computed, as LLVM's selects compute
    #: them, so gcc if-converts and vectorises the loop that calls the function (vmath's C build); else C's ``?:``
    selects: bool = False
    #: the translated functions are ``static inline __attribute__((always_inline))`` (inlined into the lane loops
    #: that call them, as numba's ``forceinline``)
    inline: bool = False
    #: modules whose functions may use ``try: ... except Exception:`` (the engine's loop, whose handlers define
    #: every output a raising statement leaves: in C that statement completes, its division giving 0, before the
    #: jump); a component's own ``try`` is refused, so it runs on numba
    try_modules: tuple = ()
    #: a translated function uses uint64 (the file then needs <stdint.h>)
    u64: bool = False
    _returns: dict = field(default_factory=dict)    # (py function, sig) -> the kind it returns (return_kind)
    _raises: dict = field(default_factory=dict)     # (py function, sig) -> whether it may raise (may_raise)
    _bodies: dict = field(default_factory=dict)     # (py function, sig) -> its analysed body, not yet rendered
    helpers: list = field(default_factory=list)     # names of the HELPERS the translation calls

    def holds(self, v: int) -> bool:
        """Whether the integer ``v`` fits the C type of an integer scalar (32 bits for hardware, else 64)."""
        bits = 32 if self.integer == "int" else 64
        return -2 ** (bits - 1) <= v < 2 ** (bits - 1)

    def helper(self, name: str) -> str:
        """C name of helper ``name`` (emitted once, before the functions)."""
        if name not in self.helpers:
            self.helpers.append(name)
        return f"rc_{name}"

    @property
    def real(self) -> str:
        return "double" if self.precision == "float64" else "float"

    def ctype(self, kind):
        if kind == U64:
            self.u64 = True
            return "uint64_t"
        return {INT: self.integer, REAL: self.real}[kind]

    def mathf(self, name):
        return name if self.precision == "float64" else name + "f"

    def const(self, v):
        if isinstance(v, (bool, np.bool_)):
            return "1" if v else "0"
        if isinstance(v, np.unsignedinteger):
            self.u64 = True
            return f"{int(v)}ULL"
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        s = repr(float(v))
        if s in ("inf", "-inf", "nan"):
            s = {"inf": "INFINITY", "-inf": "(-INFINITY)", "nan": "NAN"}[s]
            return s
        if "e" not in s and "." not in s:
            s += ".0"
        return s if self.precision == "float64" else s + "f"

    def enum_member(self, member: enum.IntEnum) -> str:
        """C form of an enumeration member: the header's constant when the record declares its enum, else its value."""
        prefix = self.enums.get(type(member))
        return f"{prefix}_{member.name}" if prefix else str(int(member))

    # ------------------------------------------------------------------ functions
    def function(self, fn, sig: tuple, top: bool = False, name: str | None = None) -> _Func:
        """Translate ``fn`` for parameter kinds ``sig`` (INT / REAL / ARRAY / a :class:`Rec` per parameter); ``name``:
        its C name (else ``rc_<module>_<function>``, with a number unless ``top``)."""
        py = _py(fn)
        key = (py, sig)
        if key in self.funcs:
            return self.funcs[key]
        if self.selects and self.zero_division:
            raise CodegenError("Translator(selects=True) computes both arms of a conditional expression: it cannot "
                               "note a division by zero in one (zero_division=True)")
        opts = getattr(fn, "targetoptions", None) or {}
        if self.zero_division and (opts.get("fastmath") or opts.get("error_model", "python") != "python"):
            # the C loop gives numba's bits and exceptions for numba's defaults only
            raise CodegenError(f"{getattr(py, '__qualname__', py)} is compiled by numba with "
                               f"{', '.join(f'{k}={opts[k]!r}' for k in ('fastmath', 'error_model') if k in opts)}, "
                               f"which the C loop does not reproduce")
        name = name or f"rc_{py.__module__.split('.')[-1]}_{py.__name__}" + ("" if top else f"_{len(self.funcs)}")
        body = self._bodies.pop(key, None) or self._body(py, sig)
        f = _Func(name, sig)
        self.funcs[key] = f
        f.text, f.ret = body.render(name)
        f.outs = body.ret if isinstance(body.ret, tuple) else ()
        self.order.append(key)
        return f

    def _body(self, py, sig: tuple) -> "_FuncBody":
        """A new :class:`_FuncBody` of the Python function ``py`` for parameter kinds ``sig`` (its types inferred)."""
        return _FuncBody(self, py, ast.parse(_source(py)).body[0], sig)

    def _analysed(self, fn, sig: tuple) -> "_FuncBody":
        """The body :meth:`function` will render for ``(fn, sig)``, made now for an analysis of it (kept)."""
        key = (_py(fn), sig)
        if key not in self._bodies:
            self._bodies[key] = self._body(_py(fn), sig)
        return self._bodies[key]

    def may_raise(self, fn, sig: tuple) -> bool:
        """Whether ``fn`` (for parameter kinds ``sig``) may note a division by zero (numba's ZeroDivisionError):
        it divides by something not a literal, calls a function that may, or calls an extern (a component)."""
        key = (_py(fn), sig)
        if key not in self._raises:
            self._raises[key] = False               # a recursive call: decided by the rest of the body
            body = self._analysed(fn, sig)
            self._raises[key] = any(body.may_raise(s) for s in body.tree.body)
        return self._raises[key]

    def return_kind(self, fn, sig: tuple):
        """The kind of what ``fn`` returns for parameter kinds ``sig`` (inferred, nothing translated), or None."""
        key = (_py(fn), sig)
        if key not in self._returns:
            self._returns[key] = None               # a recursive call while inferring: unknown
            body = self._analysed(fn, sig)
            ks = {body.returned_kind(n.value) for n in ast.walk(body.tree)
                  if isinstance(n, ast.Return) and n.value is not None}
            if ks and all(isinstance(k, tuple) for k in ks) and len({len(k) for k in ks}) == 1:
                merged = tuple(REAL if REAL in col else (col[0] if len(set(col)) == 1 else None) for col in zip(*ks))
                self._returns[key] = None if None in merged else merged   # a, b, ...: the kind of each
            else:
                self._returns[key] = ks.pop() if len(ks) == 1 else None
        return self._returns[key]

    def source(self) -> str:
        zerodiv = (f"if (r == ({self.real})0) {{ rc_zerodiv = 1; return ({self.real})0; }} " if self.zero_division
                   else "")
        helpers = [HELPERS[h].format(R=self.real, I=self.integer, pow=self.mathf("pow"), fabs=self.mathf("fabs"),
                                     sqrt=self.mathf("sqrt"), zerodiv_r=zerodiv,
                                     zerodiv_i="rc_zerodiv = 1; " if self.zero_division else "")
                   for h in self.helpers]
        return "\n\n".join(["\n".join(helpers)] * bool(helpers) + [self.funcs[k].text for k in self.order])


@dataclass
class _ArrayView:
    """An array-valued expression: C pointer (or array) expression, shape (C expressions), and how it is indexed:
    ``flat`` (``p[i]``; a 2-D flat view ``p[i * cols + j]``) or ``nested`` (a record matrix ``p[i][j]``)."""

    ptr: str
    shape: tuple
    nested: bool = False

    @property
    def length(self) -> str:
        if len(self.shape) == 1:
            return self.shape[0]
        return f"(({self.shape[0]}) * ({self.shape[1]}))"


#: identifiers a local variable or parameter may not keep in C: the keywords and what math.h declares
C_RESERVED = frozenset("""auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union unsigned void
volatile while INFINITY NAN HUGE_VAL fabs fmin fmax pow fmod atan2 hypot exp2 log2 log10 log1p expm1 cbrt round
trunc copysign nan erf erfc tgamma lgamma remainder""".split()) | MATH1 | {m + "f" for m in MATH1}


def _rename_reserved(tree: ast.FunctionDef) -> ast.FunctionDef:
    """Give parameters and locals named like a C keyword or math.h function a trailing ``_`` (``fmin`` -> ``fmin_``)."""
    own = {a.arg for a in tree.args.args}
    own |= {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
    clash = {n for n in own if n in C_RESERVED}
    if not clash:
        return tree
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id in clash:
            node.id += "_"
        elif isinstance(node, ast.arg) and node.arg in clash:
            node.arg += "_"
    return tree


class _FuncBody:
    def __init__(self, tr: Translator, py, tree: ast.FunctionDef, sig):
        tree = _rename_reserved(tree)
        self.tr, self.py, self.tree = tr, py, tree
        self.globals = names_of(py)          # closure cells first, then the module's globals
        self.params = [a.arg for a in tree.args.args]
        if tree.args.vararg or tree.args.kwarg or tree.args.kwonlyargs or tree.args.defaults:
            self.fail(tree, "default, keyword or variable arguments")
        if len(self.params) != len(sig):
            raise CodegenError(f"{py.__module__}.{py.__name__}, line {py.__code__.co_firstlineno} of "
                               f"{py.__code__.co_filename}: {len(self.params)} parameters, called with {len(sig)}")
        self.kinds = dict(zip(self.params, sig))
        self.strides = {}            # name -> column count of a reshaped 2-D view (or of a 2-D array parameter)
        self.rows = {}               # name -> row count of a reshaped 2-D view
        self.array2 = [p for p in self.params if self.kinds[p] == ARRAY2]
        self.facts = {p: self.kinds[p] for p in self.params if self.kinds[p] in (NONNEG_INT, POS_INT)}
        for p in self.facts:         # an integer the caller guarantees >= 0 or > 0 (while the body does not rebind it)
            self.kinds[p] = INT
        for p in self.array2:        # a 2-D parameter: a flat array indexed as a view of p_cols columns
            self.kinds[p] = ARRAY
            self.strides[p] = f"{p}_cols"
        self.arrays = {}             # local array name -> length expression (C)
        self.shapes = {}             # local array name -> known shape (C expressions) of a named view
        self.readonly = set()        # local views into the parameter record
        self.nested = set()          # local views that are pointers to the rows of a record matrix
        self.ret = None
        self.loops = 0                # counters of the translated for loops
        self._visiting = set()        # names whose sign is being decided (a loop bound naming its own index)
        self._try = []                # labels of the handlers of the enclosing try statements
        self._infer()

    def fail(self, node, what):
        line = getattr(node, "lineno", None)
        where = "?" if line is None else line + self.py.__code__.co_firstlineno - 1    # line in the source file
        raise CodegenError(f"{self.py.__module__}.{self.py.__name__}, line {where} of {self.py.__code__.co_filename}: "
                           f"cannot translate {what}")

    # ------------------------------------------------------------------ types
    def _pairs(self, tgt, value):
        """(target, value) pairs of an assignment; a value ``None`` for ``m, n = a.shape`` (both ints)."""
        if not isinstance(tgt, ast.Tuple):
            return [(tgt, value)]
        if isinstance(value, ast.Tuple) and len(value.elts) == len(tgt.elts):
            return list(zip(tgt.elts, value.elts))
        if isinstance(value, ast.Attribute) and value.attr == "shape":
            return [(t, ("shape", value, i)) for i, t in enumerate(tgt.elts)]
        if isinstance(value, ast.Call):                    # a, b = f(...) of a function that returns a, b
            return [(t, ("call", value, i)) for i, t in enumerate(tgt.elts)]
        self.fail(tgt, "a tuple assignment other than a, b = x, y, a, b = f(...) or m, n = a.shape")

    def _infer(self):
        changed = True
        binding = [n for n in ast.walk(self.tree) if isinstance(n, (ast.For, ast.Assign, ast.AugAssign))]
        for _ in range(6):
            if not changed:
                break
            changed = False
            for node in binding:
                if isinstance(node, ast.For) and isinstance(node.target, ast.Name):
                    changed |= self._set(node.target.id, INT)
                elif isinstance(node, ast.Assign):
                    for tgt in node.targets:
                        for t, v in self._pairs(tgt, node.value):
                            if isinstance(t, ast.Name):
                                changed |= self._set(t.id, self._item_kind(v) if isinstance(v, tuple)
                                                     else self.kind(v, soft=True))
                elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):   # a /= b: a real
                    changed |= self._set(node.target.id, REAL if isinstance(node.op, ast.Div)
                                         else self.kind(node.value, soft=True))

    def _item_kind(self, item):
        """Kind of one target of ``m, n = a.shape`` (an int) or of ``a, b = f(...)`` (what f returns there; None
        while not known, or where f does not return that many: the statement's translation says so)."""
        if item[0] == "shape":
            return INT
        ks = self._several(item[1])
        return ks[item[2]] if ks and item[2] < len(ks) else None

    def _set(self, name, kind):
        if kind is None or name in self.params and self.kinds[name] not in SCALARS:
            return False
        old = self.kinds.get(name)
        if U64 in (old, kind) and old not in (None, kind):
            raise CodegenError(f"{self.py.__module__}.{self.py.__name__}: {name!r} is a uint64 and a "
                               f"{'real' if REAL in (old, kind) else 'signed integer' if INT in (old, kind) else 'an array'}"
                               f" (numba would make it a float64): give it one type")
        if isinstance(kind, Rec) or isinstance(old, Rec):
            if old is None:
                self.kinds[name] = kind
                return True
            return False
        new = REAL if REAL in (old, kind) else (ARRAY if ARRAY in (old, kind) else kind)
        if old != new:
            self.kinds[name] = new
            return True
        return False

    def _global(self, name):
        return self.globals.get(name)

    def _enum_member(self, e):
        """The IntEnum member named by ``Cls.MEMBER`` (a global IntEnum class), else None."""
        if isinstance(e, ast.Attribute) and isinstance(e.value, ast.Name) and e.value.id not in self.kinds:
            g = self._global(e.value.id)
            if _is_enum_class(g):
                try:
                    return g[e.attr]
                except KeyError:
                    self.fail(e, f"{e.value.id}.{e.attr} (no such member)")
        return None

    def rec_kind(self, e, soft=False):
        """The :class:`Rec` of a record-valued expression (a record parameter, alias or nested field), else None."""
        if isinstance(e, ast.Name):
            k = self.kinds.get(e.id)
            return k if isinstance(k, Rec) else None
        if isinstance(e, ast.Attribute):
            base = self.rec_kind(e.value, soft)
            if base is not None:
                k = base.field(e.attr)
                return k if isinstance(k, Rec) else None
        return None

    def field_kind(self, e, soft=False):
        """Kind of ``rec.field`` (INT, REAL, an Arr or a Rec); None when ``e.value`` is not a record."""
        base = self.rec_kind(e.value, soft)
        if base is None:
            return None
        k = base.field(e.attr)
        if k is None:
            if soft:
                return None
            self.fail(e, f"parameter {e.attr!r} (not a field of the record {base.ctype}: "
                         f"{', '.join(n for n, _ in base.fields)})")
        return k

    def kind(self, e, soft=False):
        if isinstance(e, ast.Constant):
            if isinstance(e.value, str):
                return None if soft else self.fail(e, "a string")
            return INT if isinstance(e.value, (bool, int)) else REAL
        if isinstance(e, ast.Name):
            if e.id in self.kinds:
                return self.kinds[e.id]
            g = self._global(e.id)
            if isinstance(g, np.uint64):
                return U64
            if isinstance(g, (int, float)) and not isinstance(g, bool):
                return INT if isinstance(g, int) else REAL
            return None if soft else self.fail(e, f"name {e.id!r}")
        if isinstance(e, ast.Attribute):
            if isinstance(e.value, ast.Name) and e.value.id == "math":
                return REAL
            if self._enum_member(e) is not None:
                return INT
            fk = self.field_kind(e, soft)
            if fk is not None:
                return ARRAY if isinstance(fk, Arr) else fk
            return None if soft else self.fail(e, f"attribute {e.attr!r}")
        if isinstance(e, ast.BinOp):
            a, b = self.kind(e.left, soft), self.kind(e.right, soft)
            if U64 in (a, b) and None not in (a, b):
                return self._u64_op(e, a, b)
            if isinstance(e.op, ast.Div):
                return REAL
            if a is None or b is None:
                return None
            if isinstance(e.op, _BIT_OPS):
                return INT if (a, b) == (INT, INT) else (None if soft else self.fail(e, f"{type(e.op).__name__} of a real"))
            if isinstance(e.op, ast.Pow) and (a, b) == (INT, INT) and _int_literal(e.right) is None:
                return REAL                     # int ** int is a float in Python for a negative exponent
            return INT if (a, b) == (INT, INT) else REAL
        if isinstance(e, ast.UnaryOp):
            return INT if isinstance(e.op, ast.Not) else self.kind(e.operand, soft)
        if isinstance(e, ast.BoolOp) and not _boolean(e):
            ks = [self.kind(v, soft) for v in e.values]        # Python's and/or give an operand's value
            self._no_u64(e, ks, "and / or")
            return None if None in ks else (INT if all(k == INT for k in ks) else REAL)
        if isinstance(e, (ast.Compare, ast.BoolOp)):
            return INT
        if isinstance(e, ast.IfExp):
            a, b = self.kind(e.body, soft), self.kind(e.orelse, soft)
            if (a, b) == (U64, U64):
                return U64
            self._no_u64(e, (a, b), "a conditional expression")
            return None if a is None or b is None else (INT if (a, b) == (INT, INT) else REAL)
        if isinstance(e, ast.Subscript):
            if isinstance(e.value, ast.Attribute) and e.value.attr == "shape":
                return INT
            if isinstance(e.slice, ast.Slice):
                return ARRAY
            if not isinstance(e.slice, ast.Tuple) and self._ndim(e.value) == 2:
                return ARRAY                    # a row of a matrix
            return REAL
        if isinstance(e, ast.Call):
            fn = self.callee(e)
            if fn == "int" and e.args and self.kind(e.args[0], soft) == U64:
                return U64                      # numba's int() of a uint64 is a uint64
            if fn in ("int", "isfinite", "isnan", "isinf"):
                return INT
            if fn == "np.uint64":
                return U64
            if fn == "float" or fn in MATH1 or fn in MATH2:
                return REAL
            if fn in ("abs", "min", "max", "np.sign"):
                ks = [self.kind(a, soft) for a in e.args]
                self._no_u64(e, ks, fn)
                return None if None in ks else (INT if all(k == INT for k in ks) else REAL)
            if fn in ("np.empty", "np.zeros", "reshape"):
                return ARRAY
            if isinstance(fn, _Extern):
                return fn.kind
            if callable(fn):
                if not _returns_value(_py(fn)):
                    return None
                ks = self.call_sig(e.args, soft=True)
                if None in ks:
                    return None                 # decided by a later pass of the inference, once they are known
                # the kind it returns where it returns one kind, else a real
                rk = self.tr.return_kind(fn, ks)
                if isinstance(rk, tuple):
                    return None if soft else self.fail(e, "a call returning several values other than a, b = f(...)")
                return rk if rk in SCALARS else REAL
            return None if soft else self.fail(e, "call")
        return None if soft else self.fail(e, type(e).__name__)

    _U64_OPS = {ast.BitXor: "^", ast.BitAnd: "&", ast.BitOr: "|", ast.RShift: ">>", ast.LShift: "<<",
                ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}

    def _u64_op(self, e, a, b):
        """Kind of a binary operation with a uint64 operand: uint64 where both are (wrapping, as numba's)."""
        if (a, b) != (U64, U64):
            self.fail(e, "uint64 arithmetic with a signed integer or a real operand (numba computes it in float64): "
                         "convert the other operand with np.uint64(...)")
        if type(e.op) not in self._U64_OPS:
            self.fail(e, f"{type(e.op).__name__} on uint64 (only ^ & | >> << + - *)")
        return U64

    def _select_arm(self, arm):
        """An arm of a conditional expression as a select (``Translator.selects``) is computed whichever way the
        test goes: arithmetic, comparisons, constants, names, ``abs``, ``math.copysign``, ``math.fabs`` and the
        externs only (no array read, which may be out of range on the other way, and no call of a function,
        which may write, recurse or raise a flag)."""
        for n in ast.walk(arm):
            if isinstance(n, ast.Subscript):
                self.fail(n, "an array read in an arm of a conditional expression (selects compute both arms)")
            if isinstance(n, ast.Call):
                fn = self.callee(n)
                if not (isinstance(fn, _Extern) or fn in ("abs", "copysign", "fabs", "float", "int")):
                    self.fail(n, "a call in an arm of a conditional expression (selects compute both arms)")

    def int_const(self, e, v: int) -> str:
        """C text of the integer constant ``v``: an int64 as numba's (INT64_MIN written as C allows it); beyond the
        int64 range numba makes it a uint64 (``1 << 63``, ``0xFFFFFFFFFFFFFFFF``): refused, write np.uint64(...)."""
        if not -2**63 <= v < 2**63:
            self.fail(e, f"the integer constant {v} beyond int64 (numba makes it a uint64): write np.uint64(...)")
        if not self.tr.holds(v):
            self.fail(e, f"the integer constant {v} beyond the generated code's C int (32 bits): write it as a "
                         f"float, or keep integers within +-2**31")
        return "(-9223372036854775807LL - 1)" if v == -2**63 else (f"({v})" if v < 0 else str(v))

    def bit_op(self, e, a: str, b: str) -> str:
        """``&``, ``|``, ``^``, ``>>``, ``<<`` of two signed integers (numba's int64: two's complement). A shift
        count must be an integer literal within the type's width (numba's result is undefined beyond it); ``>>``
        is arithmetic (gcc's, and numba's, for a signed integer); ``<<`` shifts the unsigned bits, so a bit
        shifted into or past the sign wraps as numba's does (C's signed ``<<`` would be undefined there)."""
        if self.kind(e.left) != INT or self.kind(e.right) != INT:
            self.fail(e, f"{type(e.op).__name__} of a real")
        if isinstance(e.op, (ast.LShift, ast.RShift)):
            n, bits = _int_literal(e.right), 32 if self.tr.integer == "int" else 64
            if n is None or not 0 <= n < bits:
                self.fail(e, f"a shift by other than an integer literal from 0 to {bits - 1}")
            if isinstance(e.op, ast.LShift):
                return f"(({self.tr.integer})((unsigned {self.tr.integer})({a}) << {n}))"
            return f"({a} >> {n})"
        return f"({a} {_BIT_SYMBOL[type(e.op)]} {b})"

    def _u64_const(self, e):
        """The value of a uint64 constant (a global np.uint64, np.uint64(literal)), else None."""
        if isinstance(e, ast.Name) and e.id not in self.kinds and isinstance(self._global(e.id), np.uint64):
            return int(self._global(e.id))
        if isinstance(e, ast.Call) and isinstance(e.func, ast.Attribute) and e.func.attr == "uint64" and \
                len(e.args) == 1 and _int_literal(e.args[0]) is not None:
            return _int_literal(e.args[0]) % 2**64
        return None

    def _no_u64(self, e, kinds, what):
        if U64 in kinds:
            self.fail(e, f"{what} of a uint64 (numba's type rules for it are not C's): convert it first")

    def call_sig(self, args, soft=False) -> tuple:
        """The parameter kinds a call with ``args`` translates its callee for: a 2-D array as ARRAY2 (its column
        count passed), an integer known here to be > 0 or >= 0 as POS_INT / NONNEG_INT."""
        out = []
        for a in args:
            k = self.kind(a, soft)
            if k == ARRAY and self._ndim(a) == 2 and not self.view(a).nested:
                k = ARRAY2
            elif k == INT:
                k = POS_INT if self.positive(a) else NONNEG_INT if self.nonneg(a) else INT
            out.append(k)
        return tuple(out)

    def may_raise(self, node) -> bool:
        """Whether statement or expression ``node`` may note a division by zero (see :meth:`Translator.may_raise`)."""
        if not self.tr.zero_division:
            return False
        for n in ast.walk(node):
            if isinstance(n, ast.Call):
                fn = self.callee(n)
                if isinstance(fn, _Extern):
                    return True
                if callable(fn) and self.tr.may_raise(fn, self.call_sig(n.args)):
                    return True
            elif isinstance(n, ast.BinOp) and isinstance(n.op, ast.Div) and not self.number(n.right):
                return True                           # a divisor that is not a literal, or a literal 0 (rc_div)
            elif isinstance(n, ast.AugAssign) and isinstance(n.op, ast.Div) and not self.number(n.value):
                return True
            elif isinstance(n, ast.BinOp) and isinstance(n.op, (ast.FloorDiv, ast.Mod)) and \
                    not (self.nonneg(n.left) and self.positive(n.right)):
                return True
            elif isinstance(n, ast.BinOp) and isinstance(n.op, ast.Pow) and self.kind(n.right, soft=True) == INT and \
                    not (_int_literal(n.right) is not None and _int_literal(n.right) >= 0):
                return True
        return False

    def _ndim(self, e):
        """Known number of dimensions of an array expression (2 for record matrices and 2-D views), else 1."""
        if isinstance(e, ast.Attribute):
            fk = self.field_kind(e, soft=True)
            if isinstance(fk, Arr):
                return len(fk.shape)
        if isinstance(e, ast.Name) and (e.id in self.strides or len(self.shapes.get(e.id, ())) == 2):
            return 2
        return 1

    def callee(self, call):
        f = call.func
        if isinstance(f, ast.Name):
            if f.id in ("int", "float", "abs", "min", "max", "range"):
                return f.id
            if f.id in self.tr.externs and f.id not in self.kinds:
                got = self.tr.externs[f.id]
                return _Extern(*got) if isinstance(got, tuple) else _Extern(got)
            g = self._global(f.id)
            if g is None:
                self.fail(call, f"call of unknown {f.id!r}")
            if isinstance(g, type):
                self.fail(call, f"call of the class {f.id!r}")
            return g
        if isinstance(f, ast.Attribute):
            if isinstance(f.value, ast.Name) and f.value.id == "math" and (f.attr in MATH1 or f.attr in MATH2 or
                                                                           f.attr in ("isfinite", "isnan", "isinf")):
                return f.attr
            if isinstance(f.value, ast.Name) and f.value.id == "np" and f.attr in ("empty", "zeros", "sign", "uint64"):
                return f"np.{f.attr}"
            if f.attr == "reshape":
                return "reshape"
        self.fail(call, "call")

    # ------------------------------------------------------------------ signs (for // and %)
    def nonneg(self, e) -> bool:
        """Whether integer expression ``e`` is provably >= 0: a non-negative literal or global, a shape, a
        range index from a non-negative start never assigned otherwise, or +, *, //, %, max, abs of such."""
        n = _int_literal(e)
        if n is not None:
            return n >= 0
        if isinstance(e, ast.Name):
            g = self._global(e.id) if e.id not in self.kinds else None
            if isinstance(g, int) and not isinstance(g, bool):
                return g >= 0
            if e.id in self.facts:
                return not self._rebound(e.id)
            return self._index(e.id) or self._set_nonneg(e.id)
        if isinstance(e, ast.Subscript) and isinstance(e.value, ast.Attribute) and e.value.attr == "shape":
            return True
        if isinstance(e, ast.BinOp) and isinstance(e.op, (ast.Add, ast.Mult, ast.FloorDiv, ast.Mod)):
            return self.nonneg(e.left) and self.nonneg(e.right)
        if isinstance(e, ast.Call) and isinstance(e.func, ast.Name) and e.func.id in ("max", "min") and \
                e.func.id not in self.kinds:
            ok = [self.nonneg(a) for a in e.args]
            return any(ok) if e.func.id == "max" else all(ok)
        return False

    def positive(self, e) -> bool:
        """Whether integer expression ``e`` is a positive literal or global constant, a parameter the caller
        guarantees positive, or the sum of a positive and a non-negative one."""
        if isinstance(e, ast.Name) and self.facts.get(e.id) == POS_INT:
            return not self._rebound(e.id)
        if isinstance(e, ast.BinOp) and isinstance(e.op, ast.Add):
            return (self.positive(e.left) and self.nonneg(e.right)) or (self.nonneg(e.left) and self.positive(e.right))
        n = _int_literal(e)
        if n is None and isinstance(e, ast.Name) and e.id not in self.kinds:
            g = self._global(e.id)
            n = g if isinstance(g, int) and not isinstance(g, bool) else None
        return n is not None and n > 0

    @functools.cached_property
    def _bindings(self) -> dict:
        """name -> [(kind, statement, target)] for every ``for`` ("for"), assignment ("assign") and augmented or
        annotated assignment ("aug") whose target names it anywhere (walked once per function)."""
        out: dict = {}
        for node in ast.walk(self.tree):
            if isinstance(node, ast.For):
                kind, tgts = "for", [node.target]
            elif isinstance(node, ast.Assign):
                kind, tgts = "assign", node.targets
            elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
                kind, tgts = "aug", [node.target]
            else:
                continue
            for t in tgts:
                for name in _bound(t):
                    out.setdefault(name, []).append((kind, node, t))
        return out

    def _set_nonneg(self, name) -> bool:
        """``name`` (not a parameter) is only ever assigned plainly (``n = x.shape[0]``, ``m, n = a, b``) from values
        that are provably >= 0."""
        if name in self.params or name in self._visiting:
            return False
        values = []
        for kind, node, tgt in self._bindings.get(name, ()):
            if kind != "assign" or not isinstance(tgt, (ast.Name, ast.Tuple)):
                return False
            for t, v in self._pairs(tgt, node.value):
                if isinstance(t, ast.Name) and t.id == name:
                    values.append(v)
                elif any(isinstance(n, ast.Name) and n.id == name for n in ast.walk(t)):
                    return False
        if not values:
            return False
        self._visiting.add(name)
        try:
            return all((isinstance(v, tuple) and v[0] == "shape") or (not isinstance(v, tuple) and self.nonneg(v))
                       for v in values)      # ("shape", ...): one of a.shape
        finally:
            self._visiting.discard(name)

    def _rebound(self, name) -> bool:
        """``name`` is assigned somewhere in the body (or is a loop target)."""
        return name in self._bindings

    def _index(self, name) -> bool:
        """``name`` is only ever the target of ``for name in range(...)`` loops starting at a non-negative value."""
        if name in self._visiting or name in self.params:
            return False
        loops = []
        for kind, node, t in self._bindings.get(name, ()):
            if kind == "for":
                if isinstance(t, ast.Name) and t.id == name:
                    loops.append(node)
            elif any(isinstance(x, ast.Name) and x.id == name for x in (t.elts if isinstance(t, ast.Tuple) else [t])):
                return False
        if not loops:
            return False
        self._visiting.add(name)
        try:
            for f in loops:
                it = f.iter
                if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"):
                    return False
                if len(it.args) > 1 and not self.nonneg(it.args[0]):
                    return False
            return True
        finally:
            self._visiting.discard(name)

    # ------------------------------------------------------------------ records
    def rec_ptr(self, e) -> str:
        """C pointer to a record-valued expression."""
        if isinstance(e, ast.Name):
            return e.id
        return f"(&{self.member(e)})"

    def member(self, e) -> str:
        """C lvalue of ``rec.field``: ``c->field`` for a record pointer, ``c->nominal.field`` for a nested record."""
        v = e.value
        if isinstance(v, ast.Name):
            return f"{v.id}->{e.attr}"
        return f"{self.member(v)}.{e.attr}"

    # ------------------------------------------------------------------ expressions
    def expr(self, e) -> str:
        tr = self.tr
        folded = _folded_int(e)
        if folded is not None:                  # an integer literal, or literals CPython folds into one
            return self.int_const(e, folded)
        if isinstance(e, ast.Constant):
            if isinstance(e.value, str):
                self.fail(e, "a string")
            return tr.const(e.value)
        if isinstance(e, ast.Name):
            if e.id in self.kinds:
                if self.kinds[e.id] not in SCALARS:
                    self.fail(e, f"the array or record {e.id!r} as a number")
                return e.id
            g = self._global(e.id)
            if isinstance(g, np.uint64):
                return tr.const(g)
            if isinstance(g, enum.IntEnum):
                return tr.enum_member(g)
            if isinstance(g, (int, np.integer)) and not isinstance(g, (bool, np.bool_)):
                return self.int_const(e, int(g))
            if isinstance(g, float):
                return tr.const(g)
            self.fail(e, f"name {e.id!r}")
        if isinstance(e, ast.Attribute):
            if isinstance(e.value, ast.Name) and e.value.id == "math":
                if e.attr == "pi":
                    return tr.const(math.pi)
                if e.attr == "inf":
                    return "INFINITY"
                if e.attr == "nan":
                    return "NAN"
            m = self._enum_member(e)
            if m is not None:
                return tr.enum_member(m)
            fk = self.field_kind(e)
            if fk in (INT, REAL):
                return self.member(e)
            if fk is not None:
                self.fail(e, f"the parameter {e.attr!r} (an array or record) as a number")
            self.fail(e, f"attribute {e.attr}")
        if isinstance(e, ast.BinOp):
            a, b = self.expr(e.left), self.expr(e.right)
            ka, kb = self.kind(e.left), self.kind(e.right)
            if U64 in (ka, kb):
                self._u64_op(e, ka, kb)
                if isinstance(e.op, (ast.RShift, ast.LShift)) and (self._u64_const(e.right) or 0) >= 64:
                    return f"((void)({a}), ({tr.ctype(U64)})0)"  # numba's answer; a C shift by 64 or more is undefined
                return f"({a} {self._U64_OPS[type(e.op)]} {b})"
            if isinstance(e.op, ast.Pow):
                if (ka, kb) == (INT, INT):
                    n = _int_literal(e.right)
                    if n is None or n < 0:
                        self.fail(e, "int ** int with an exponent other than a non-negative literal (Python "
                                     "returns a float for a negative one); write float(a) ** b")
                    # in the translator's integer type: (3) * (3) * ... alone is C's int, where 3 ** 25 overflows
                    return "(" + " * ".join([f"(({tr.integer})({a}))"] * n) + ")" if n else "1"
                if kb == INT:                     # numba: exponentiation by squaring, as rc_powi
                    if _int_literal(e.right) == 2:
                        return self.pow(e.left, e.right, a, b)          # x * x
                    return f"{tr.helper('powi')}({a}, {b})"
                return self.pow(e.left, e.right, a, b)
            if isinstance(e.op, ast.Div):
                if (ka, kb) == (INT, INT):
                    a = f"({tr.real})({a})"
                if tr.zero_division and not self.number(e.right):         # a literal 0 too: numba raises
                    return f"{tr.helper('div')}({a}, {b})"
                return f"({a} / {b})"
            if isinstance(e.op, (ast.FloorDiv, ast.Mod)):
                sym = "//" if isinstance(e.op, ast.FloorDiv) else "%"
                if (ka, kb) != (INT, INT):
                    self.fail(e, f"{sym} on reals")
                if not (self.nonneg(e.left) and self.positive(e.right)):
                    # Python floors where C truncates toward zero, and raises for a zero divisor: the helper's
                    # answer (C's operator where both signs are known)
                    return f"{tr.helper('ifloordiv' if sym == '//' else 'imod')}({a}, {b})"
                return f"({a} / {b})" if sym == "//" else f"({a} % {b})"
            if isinstance(e.op, _BIT_OPS):
                return self.bit_op(e, a, b)
            op = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}.get(type(e.op))
            if op is None:
                self.fail(e, type(e.op).__name__)
            return f"({a} {op} {b})"
        if isinstance(e, (ast.UnaryOp, ast.Compare)):
            if isinstance(e, ast.Compare):
                ks = {self.kind(x) for x in (e.left, *e.comparators)}
                if U64 in ks and len(ks) > 1:
                    self.fail(e, "a comparison of a uint64 with another type (numba compares in float64)")
            return unary_or_compare(e, self.expr, self.fail)
        if isinstance(e, ast.BoolOp):
            if _boolean(e):
                j = " && " if isinstance(e.op, ast.And) else " || "
                return "(" + j.join(self.expr(v) for v in e.values) + ")"
            # Python's value: `a and b` is b if a is true, else a; `a or b` is a if a is true, else b (numba too)
            for v in e.values[:-1]:
                if not _simple(v):
                    self.fail(v, "`and` / `or` giving a value (an operand that is not a comparison) whose operand "
                                 "calls a function (it would be evaluated twice): write it with if/else")
            out = self.expr(e.values[-1])
            for v in reversed(e.values[:-1]):
                a = self.expr(v)
                out = f"(({a}) ? ({out}) : ({a}))" if isinstance(e.op, ast.And) else f"(({a}) ? ({a}) : ({out}))"
            if self.kind(e) == REAL:
                out = f"(({tr.real}){out})"
            return out
        if isinstance(e, ast.IfExp):
            if tr.selects:                  # both arms computed (function arguments), then a select
                for arm in (e.body, e.orelse):
                    self._select_arm(arm)
                k, test = self.kind(e), self.expr(e.test)
                if self.kind(e.test) in (REAL, U64):           # its truth, not its value narrowed to an integer
                    test = f"(({test}) != 0)"
                return (f"{tr.helper({INT: 'seli', REAL: 'selr', U64: 'selu'}[k])}({test}, "
                        f"{self.expr(e.body)}, {self.expr(e.orelse)})")
            return f"({self.expr(e.test)} ? {self.expr(e.body)} : {self.expr(e.orelse)})"
        if isinstance(e, ast.Subscript):
            return self.subscript(e)
        if isinstance(e, ast.Call):
            return self.call(e)
        self.fail(e, type(e).__name__)

    def number(self, e):
        """The value of a numeric literal or of a global number numba freezes as a constant, else None."""
        if isinstance(e, ast.UnaryOp) and isinstance(e.op, (ast.USub, ast.UAdd)):
            v = self.number(e.operand)
            return None if v is None else (-v if isinstance(e.op, ast.USub) else v)
        if isinstance(e, ast.Constant):
            v = e.value
        elif isinstance(e, ast.Name) and e.id not in self.kinds:
            v = self._global(e.id)
        else:
            return None
        if isinstance(v, (int, float)) and not isinstance(v, (bool, enum.Enum)):
            return float(v)
        return None

    def pow(self, base, expo, a, b) -> str:
        """``base ** expo`` on reals (and ``math.pow``) as numba's code computes it: LLVM rewrites its
        ``llvm.pow`` with a constant operand (pow(2**n, x) -> exp2(x * n), pow(x, 2.0) -> x * x,
        pow(x, -1.0) -> 1 / x, pow(x, 0.5) -> sqrt), which differ from the C library's pow in the last bit."""
        tr = self.tr
        cb, ce = self.number(base), self.number(expo)
        if self.kind(base) == INT:                  # numba converts it: n ** 2.0 is a float (no int overflow)
            a = f"(({tr.real})({a}))"
        return real_pow(a, b, cb, ce, tr.const, tr.mathf, tr.helper)

    def view(self, e) -> _ArrayView:
        """The :class:`_ArrayView` of an array-valued expression."""
        if isinstance(e, ast.Name) and self.kinds.get(e.id) == ARRAY:
            if e.id in self.shapes:
                return _ArrayView(e.id, self.shapes[e.id], nested=e.id in self.nested)
            if e.id in self.strides:
                cols = self.strides[e.id]
                rows = self.rows.get(e.id) or f"(({cols}) != 0 ? ({self.length(e.id)}) / ({cols}) : 0)"
                return _ArrayView(e.id, (rows, cols))
            return _ArrayView(e.id, (self.length(e.id),))
        if isinstance(e, ast.Attribute):
            fk = self.field_kind(e)
            if isinstance(fk, Arr):
                return _ArrayView(self.member(e), tuple(str(d) for d in fk.shape), nested=len(fk.shape) == 2)
            if fk is not None:
                self.fail(e, f"the parameter {e.attr!r} as an array (it is not one)")
        if isinstance(e, ast.Subscript) and isinstance(e.slice, ast.Slice):
            v = self.view(e.value)
            if len(v.shape) != 1:
                self.fail(e, "a slice of a matrix")
            if e.slice.step is not None:
                self.fail(e, "a slice with a step")
            lo = self.index(e.slice.lower, v.length) if e.slice.lower is not None else "0"
            hi = self.index(e.slice.upper, v.length) if e.slice.upper is not None else v.length
            return _ArrayView(f"({v.ptr} + {lo})", (f"(({hi}) - ({lo}))",))
        if isinstance(e, ast.Subscript) and not isinstance(e.slice, ast.Tuple) and self._ndim(e.value) == 2:
            v = self.view(e.value)                  # row i of a matrix
            i = self.expr(e.slice)
            if v.nested:
                return _ArrayView(f"{v.ptr}[{i}]", (v.shape[1],))
            return _ArrayView(f"({v.ptr} + ({i}) * ({v.shape[1]}))", (v.shape[1],))
        self.fail(e, "array expression")

    def array_ref(self, e):
        """(pointer expression, length expression) for an array-valued expression passed to a helper."""
        if isinstance(e, ast.Name) and e.id in self.strides:       # a whole 2-D array: its own element count
            return e.id, self.length(e.id)
        v = self.view(e)
        if v.nested:
            self.fail(e, "a matrix parameter passed to a function (pass a row, c.K[i], or index it here)")
        return v.ptr, v.length

    def length(self, name):
        if name in self.arrays:
            return self.arrays[name]
        return f"{name}_len"

    def subscript(self, e):
        v = e.value
        if isinstance(v, ast.Call) and self._several(v):
            self.fail(e, "a call returning several values, indexed (write a, b = f(...))")
        if isinstance(v, ast.Attribute) and v.attr == "shape":
            if not isinstance(e.slice, ast.Constant) or not isinstance(e.slice.value, int):
                self.fail(e, "a shape index other than a constant")
            return self.shape_dim(v, e.slice.value)
        if isinstance(e.slice, ast.Slice):
            self.fail(e, "a slice outside a call argument")
        a = self.view(v)
        if isinstance(e.slice, ast.Tuple):
            if len(e.slice.elts) != 2 or len(a.shape) != 2:
                self.fail(e, "multi-dimensional index")
            i, j = (self.index(x, n) for x, n in zip(e.slice.elts, a.shape))
            if a.nested:
                return f"{a.ptr}[{i}][{j}]"
            return f"{a.ptr}[({i}) * ({a.shape[1]}) + ({j})]"
        if len(a.shape) == 2:
            self.fail(e, "a matrix row as a number")
        return f"{a.ptr}[{self.index(e.slice, a.shape[0])}]"

    def index(self, e, length: str) -> str:
        """C index of Python index ``e`` along an axis of ``length``: a negative literal counts from the end
        (``y[-1]`` -> ``y[n - 1]``), as in Python."""
        n = _int_literal(e)
        if n is not None and n < 0:
            return f"(({length}) - {-n})"
        if self.kind(e) != INT:
            self.fail(e, "an index that is not an integer")
        if self.nonneg(e):
            return self.expr(e)
        # a computed index that may be negative counts from the end, as in Python and numba (C would not wrap it)
        return f"{self.tr.helper('index')}({self.expr(e)}, {length})"

    def shape_dim(self, shape_attr, k) -> str:
        """``a.shape[k]``: the known length of a record array or alias, ``a_len`` for an array parameter."""
        a = shape_attr.value
        if isinstance(a, ast.Name) and self.kinds.get(a.id) == ARRAY and a.id not in self.shapes \
                and a.id not in self.strides:
            if k != 0:
                self.fail(shape_attr, f"{a.id}.shape[{k}] of a vector")
            return self.length(a.id)
        v = self.view(a)
        if k >= len(v.shape):
            self.fail(shape_attr, f"shape[{k}] of an array of {len(v.shape)} dimension(s)")
        return v.shape[k]

    def call(self, e, several: bool = False):
        """C text of the call ``e``; ``several``: the caller takes apart what it returns (``a, b = f(...)``,
        ``return f(...)``) and appends the pointers itself."""
        fn = self.callee(e)
        tr = self.tr
        args = e.args
        if e.keywords:
            self.fail(e, "keyword arguments")
        if fn == "int":
            if self.kind(args[0]) == U64:
                return f"({self.expr(args[0])})"
            return f"(({tr.integer})({self.expr(args[0])}))"
        if fn == "np.uint64":
            if len(args) != 1 or self.kind(args[0]) not in (INT, U64):
                self.fail(e, "np.uint64 of something other than one integer")
            n = _int_literal(args[0])
            if n is not None:
                return tr.const(np.uint64(n % 2**64))
            return f"(({tr.ctype(U64)})({self.expr(args[0])}))"
        if fn in ("isfinite", "isnan", "isinf"):
            if len(args) != 1 or self.kind(args[0]) not in (INT, REAL):
                self.fail(e, f"math.{fn} of something other than one number")
            return f"({fn}(({tr.real})({self.expr(args[0])})) != 0)"
        if isinstance(fn, _Extern):
            cargs = []
            for a in args:
                k = self.kind(a)
                cargs.append(self.array_ref(a)[0] if k == ARRAY else self.rec_ptr(a) if isinstance(k, Rec)
                             else self.expr(a))
            return f"{fn.cname}({', '.join(cargs)})"
        if fn == "float":
            return f"(({tr.real})({self.expr(args[0])}))"
        if fn in ("abs", "np.sign") or (isinstance(fn, str) and fn in MATH1):
            if len(args) != 1:
                self.fail(e, f"{fn} of {len(args)} arguments")
            integer = self.kind(args[0]) == INT
            if fn == "abs":
                return (f"{tr.helper('iabs')}({self.expr(args[0])})" if integer
                        else f"{tr.mathf('fabs')}({self.expr(args[0])})")
            if fn == "np.sign":
                return f"{tr.helper('isign' if integer else 'rsign')}({self.expr(args[0])})"
            if fn in ("floor", "ceil") and tr.integer != "int":
                # numba's are int64 (the C loop's integer): a NaN, an infinity or |x| >= 2**63 converts as LLVM's
                # fptosi does on this machine (x86-64: INT64_MIN), not to +-inf or NaN
                return f"(({tr.real})({tr.integer})({tr.mathf(fn)}({self.expr(args[0])})))"
            if fn in ("floor", "ceil"):           # Python's are integers: no -0.0 (floor(-0.0), ceil(-0.5))
                return f"({tr.mathf(fn)}({self.expr(args[0])}) + {tr.const(0.0)})"
            return f"{tr.mathf(fn)}({self.expr(args[0])})"
        if fn in ("min", "max"):
            if len(args) != 2:
                self.fail(e, f"{fn} of {len(args)} arguments")
            a, b = (self.expr(x) for x in args)
            integer = all(self.kind(x) == INT for x in args)
            return f"{tr.helper(('i' if integer else 'r') + fn)}({a}, {b})"
        if isinstance(fn, str) and fn in MATH2:
            if len(args) != 2:
                self.fail(e, f"math.{fn} of {len(args)} arguments")
            if fn == "pow":
                return self.pow(args[0], args[1], self.expr(args[0]), self.expr(args[1]))
            return f"{tr.mathf(fn)}({self.expr(args[0])}, {self.expr(args[1])})"
        if callable(fn):
            sig, cargs = self.call_sig(args), []
            for a, k in zip(args, sig):
                if k in (ARRAY, ARRAY2):
                    p, n = self.array_ref(a)
                    cargs += [p, n] + ([self.view(a).shape[1]] if k == ARRAY2 else [])
                elif isinstance(k, Rec):
                    cargs.append(self.rec_ptr(a))
                else:
                    cargs.append(self.expr(a))
            f = tr.function(fn, sig)
            if f.outs and not several:
                self.fail(e, "a call returning several values other than a, b = f(...) or return f(...)")
            return f"{f.name}({', '.join(cargs)})"
        self.fail(e, "call")

    # ------------------------------------------------------------------ statements
    def render(self, cname):
        lines = []
        for stmt in self.tree.body:
            lines += self.stmt(stmt, 1)
        tr = self.tr
        params = []
        for p in self.params:
            k = self.kinds[p]
            if k == ARRAY:
                params += [f"{tr.real} *{p}", f"{tr.length} {p}_len"] + [f"{tr.length} {p}_cols"] * (p in self.array2)
            elif isinstance(k, Rec):
                params.append(f"{k.ctype} *{p}")
            else:
                params.append(f"{tr.ctype(k)} {p}")
        locs = [n for n, k in self.kinds.items() if n not in self.params and k in SCALARS]
        decl = [f"    {tr.ctype(self.kinds[n])} {n};" for n in locs]
        used = [f"(void){p};" for p in self.params] + [f"(void){p}_len;" for p in self.params
                                                         if self.kinds[p] == ARRAY]
        used += [f"(void){p}_cols;" for p in self.array2]
        decl.append("    " + " ".join(used))
        if isinstance(self.ret, tuple) and (not self.tree.body or not isinstance(self.tree.body[-1], ast.Return) or any(
                isinstance(n, ast.Return) and n.value is None for n in ast.walk(self.tree))):
            self.fail(self.tree, "a function returning several values that does not end with return a, b (or "
                                 "returns nothing somewhere: numba raises there)")
        if isinstance(self.ret, tuple):             # return a, b: through pointers to the caller's variables
            params += [f"{tr.ctype(k)} *rc_out{i}" for i, k in enumerate(self.ret)]
            ret = "void"
        else:
            ret = "void" if self.ret is None else tr.ctype(self.ret)
        head = f"static {'inline __attribute__((always_inline)) ' * tr.inline}{ret} {cname}({', '.join(params) or 'void'})"
        return head + " {\n" + "\n".join(decl + lines) + "\n}", ret

    def stmt(self, s, d):
        """C lines of statement ``s`` at depth ``d``; inside a ``try``, a statement that may note a division by
        zero is followed by the jump to the handler (numba's exception stops the body there)."""
        lines = self._stmt(s, d)
        if self._try and isinstance(s, (ast.Expr, ast.Assign, ast.AugAssign)) and self.may_raise(s):
            lines.append("    " * d + f"if (rc_zerodiv) goto {self._try[-1]};")
        return lines

    def try_except(self, s, d):
        """``try: ... except Exception: ...`` (the C loop only): the body, each statement that may divide by zero
        followed by a test of ``rc_zerodiv`` that jumps to the handler, as numba's ZeroDivisionError does."""
        ind = "    " * d
        if not self.tr.zero_division:
            self.fail(s, "try/except (C has no exceptions)")
        if self.py.__module__ not in self.tr.try_modules:
            self.fail(s, "try/except in a component (the C build cannot stop a statement part way, as numba's "
                         "exception does; numba runs it)")
        if any(isinstance(n, ast.Call) and self.callee(n) in ("np.empty", "np.zeros") for n in ast.walk(s)):
            self.fail(s, "an array allocated inside try/except")
        hd = s.handlers[0] if len(s.handlers) == 1 else None
        if s.orelse or s.finalbody or hd is None or hd.name or not (
                hd.type is None or (isinstance(hd.type, ast.Name) and hd.type.id == "Exception")):
            self.fail(s, "a try other than try: ... except Exception: ... (one handler, no else, no finally)")
        self.loops += 1
        n = self.loops
        self._try.append(f"rc_except_{n}")
        try:
            body = [x for b in s.body for x in self.stmt(b, d + 1)]
        finally:
            self._try.pop()
        handler = [x for b in hd.body for x in self.stmt(b, d + 1)]
        if not any(f"goto rc_except_{n};" in line for line in body):
            return [ind + "{"] + body + [ind + "}"]          # nothing in the body can raise: no handler
        return ([ind + "{"] + body + [ind + f"    goto rc_tried_{n};", ind + "}", ind + f"rc_except_{n}: {{",
                                      ind + "    rc_zerodiv = 0;"] + handler + [ind + "}", ind + f"rc_tried_{n}: ;"])

    def _stmt(self, s, d):
        ind = "    " * d
        if isinstance(s, ast.Try):
            return self.try_except(s, d)
        if isinstance(s, ast.Expr):
            if isinstance(s.value, ast.Constant):      # docstring
                return []
            return [ind + self.expr(s.value) + ";"]
        if isinstance(s, ast.Pass):
            return []
        if isinstance(s, ast.Return):
            if s.value is None:
                return [ind + "return;"]
            if isinstance(s.value, ast.Tuple):
                return self.return_tuple(s, ind)
            if isinstance(s.value, ast.Call) and self._several(s.value):
                return self.return_call_tuple(s, s.value, ind)
            if isinstance(self.ret, tuple):
                self.fail(s, "returning one value and, elsewhere, several")
            k = self.kind(s.value)
            if k not in SCALARS:
                self.fail(s, "returning an array or a record")
            if self._try and self.may_raise(s.value):
                self.fail(s, "inside try, a return value that may divide by zero (assign it first)")
            if U64 in (self.ret, k) and self.ret not in (None, k):
                self.fail(s, "returning a uint64 and another type")
            self.ret = REAL if REAL in (self.ret, k) else k
            return [ind + f"return {self.expr(s.value)};"]
        if isinstance(s, ast.Assign):
            if len(s.targets) > 1:
                self.fail(s, "a chained assignment a = b = ... (write one assignment per name)")
            if isinstance(s.targets[0], ast.Tuple) and isinstance(s.value, ast.Call):
                return self.assign_call_tuple(s, s.targets[0].elts, s.value, ind)
            if isinstance(s.targets[0], ast.Tuple) and isinstance(s.value, ast.Tuple) and \
                    len(s.targets[0].elts) == len(s.value.elts) and len(s.value.elts) > 1:
                if all(self.kind(v, soft=True) in SCALARS for v in s.value.elts):
                    return self.tuple_assign(s.targets[0].elts, s.value.elts, ind)
                names = {t.id for t in s.targets[0].elts if isinstance(t, ast.Name)}
                if any(isinstance(n, ast.Name) and n.id in names for v in s.value.elts for n in ast.walk(v)):
                    self.fail(s, "a tuple assignment of arrays whose values read its own targets")
            out = []
            for tgt in s.targets:
                for t, v in self._pairs(tgt, s.value):
                    if isinstance(v, tuple):            # m, n = a.shape
                        if not isinstance(t, ast.Name):
                            self.fail(t, "assignment target")
                        out.append(ind + f"{t.id} = {self.shape_dim(v[1], v[2])};")
                    else:
                        out += self.assign(t, v, ind)
            return out
        if isinstance(s, ast.AugAssign):
            op = {ast.Add: "+=", ast.Sub: "-=", ast.Mult: "*=", ast.Div: "/="}.get(type(s.op))
            if op is None:
                self.fail(s, "augmented assignment")
            if isinstance(s.target, ast.Name):
                if self.kinds.get(s.target.id) not in SCALARS:
                    self.fail(s, f"augmented assignment to the array or record {s.target.id!r}")
                tgt = s.target.id
            else:
                self._writable(s.target)
                tgt = self.subscript(s.target)
            if op == "/=" and self.tr.zero_division:      # the division's zero check (rc_div), as a / b has it
                return [ind + f"{tgt} = {self.expr(ast.copy_location(ast.BinOp(s.target, ast.Div(), s.value), s))};"]
            return [ind + f"{tgt} {op} {self.expr(s.value)};"]
        if isinstance(s, ast.For):
            it = s.iter
            if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                    and isinstance(s.target, ast.Name)) or s.orelse:
                self.fail(s, "a loop other than for i in range(...)")
            if it.keywords or not 1 <= len(it.args) <= 3:
                self.fail(s, "range() other than range(stop), range(start, stop) or range(start, stop, step)")
            for x in it.args:
                if self.kind(x) != INT:
                    self.fail(x, "a range bound that is not an integer")
                if self._try and self.may_raise(x):
                    self.fail(x, "inside try, a range bound that may divide by zero (assign it first)")
            if len(it.args) == 3 and (_int_literal(it.args[2]) is None or _int_literal(it.args[2]) <= 0):
                self.fail(it.args[2], "a range step other than a positive integer literal (a negative or computed "
                                      "step would need a different loop test)")
            a = [self.expr(x) for x in it.args]
            lo, hi, st = ("0", a[0], "1") if len(a) == 1 else (a[0], a[1], a[2] if len(a) == 3 else "1")
            v = s.target.id
            self.loops += 1
            k, n = f"_k{self.loops}", f"_n{self.loops}"       # bounds read once; the body may rebind v, as in Python
            body = [x for b in s.body for x in self.stmt(b, d + 1)]
            # a step beyond 1 stops before the counter passes the bound (k += step could overflow past INT64_MAX,
            # and a wrapped counter never ends the loop): the distance left, in unsigned arithmetic (exact for k < n)
            inc = (f"{k} += {st}" if st == "1" else
                   f"{k} = ((unsigned {self.tr.integer})({n}) - (unsigned {self.tr.integer})({k}) > "
                   f"(unsigned {self.tr.integer})({st})) ? {k} + {st} : {n}")
            return ([ind + f"for ({self.tr.integer} {k} = {lo}, {n} = {hi}; {k} < {n}; {inc}) {{",
                     ind + f"    {v} = {k}; (void){v};"]
                    + body + [ind + "}"])
        if isinstance(s, (ast.Break, ast.Continue)):
            return [ind + ("break;" if isinstance(s, ast.Break) else "continue;")]
        if isinstance(s, ast.If):
            test, pre = self.expr(s.test), []
            if self._try and self.may_raise(s.test):       # the test first, then the jump, then the branch
                self.loops += 1
                pre = [ind + f"const int _c{self.loops} = (({test}) != 0);",
                       ind + f"if (rc_zerodiv) goto {self._try[-1]};"]
                test = f"_c{self.loops}"
            out = pre + [ind + f"if ({test}) {{"] + [x for b in s.body for x in self.stmt(b, d + 1)]
            if s.orelse:
                out += [ind + "} else {"] + [x for b in s.orelse for x in self.stmt(b, d + 1)]
            out += [ind + "}"]
            return [ind + "{"] + ["    " + x for x in out] + [ind + "}"] if pre else out
        self.fail(s, type(s).__name__)

    def return_tuple(self, s, ind):
        """``return a, b``: each value into a temporary, then through the caller's pointers ``rc_out0``, ``rc_out1``."""
        ks = [self.kind(v) for v in s.value.elts]
        if any(k not in SCALARS for k in ks) or len(ks) < 2:
            self.fail(s, "returning a tuple of other than two or more numbers")
        if self._try and self.may_raise(s.value):
            self.fail(s, "inside try, a return value that may divide by zero (assign it first)")
        self._merge_returned(s, ks)
        self.loops += 1
        n = self.loops
        lines = [ind + "{"]
        lines += [ind + f"    {self.tr.ctype(k)} _rv{n}_{i} = {self.expr(v)};" for i, (k, v) in enumerate(zip(ks, s.value.elts))]
        lines += [ind + f"    *rc_out{i} = _rv{n}_{i};" for i in range(len(ks))]
        return lines + [ind + "    return;", ind + "}"]

    def returned_kind(self, v):
        """Kind of the value of ``return v`` (a tuple of kinds for ``return a, b`` or ``return f(...)`` of such an f;
        None where not yet known)."""
        if isinstance(v, ast.Tuple):
            return tuple(self.kind(x, soft=True) for x in v.elts)
        return (self._several(v) if isinstance(v, ast.Call) else None) or self.kind(v, soft=True)

    def _several(self, call):
        """The kinds a call of a function returning several values gives (a tuple), else None (also while its
        arguments' kinds are not known)."""
        fn = self.callee(call)
        if not callable(fn) or isinstance(fn, _Extern):
            return None
        ks = self.call_sig(call.args, soft=True)
        rk = None if None in ks else self.tr.return_kind(fn, ks)
        return rk if isinstance(rk, tuple) else None

    def return_call_tuple(self, s, call, ind):
        """``return f(...)`` of a function that returns ``a, b``: f writes them through this function's pointers."""
        if self._try:
            self.fail(s, "inside try, return f(...) of a function returning several values")
        text = self.call(call, several=True)
        rk = self.tr.funcs[(_py(self.callee(call)), self.call_sig(call.args))].outs
        self._merge_returned(s, rk)
        self.loops += 1
        n = self.loops
        outs = ", ".join(f"&_rf{n}_{i}" for i in range(len(rk)))      # the callee's kinds, then this function's
        return ([ind + "{"] + [ind + f"    {self.tr.ctype(k)} _rf{n}_{i};" for i, k in enumerate(rk)]
                + [ind + "    " + text[:-1] + ("" if text.endswith("()") else ", ") + outs + ");"]
                + [ind + f"    *rc_out{i} = _rf{n}_{i};" for i in range(len(rk))] + [ind + "    return;", ind + "}"])

    def _merge_returned(self, s, ks):
        """This function returns the kinds ``ks`` at ``s`` too: the kinds it returns, merged (a real where any
        return gives a real, as numba unifies them)."""
        if self.ret is not None and (not isinstance(self.ret, tuple) or len(self.ret) != len(ks)):
            self.fail(s, "returning tuples of different lengths, or a tuple and, elsewhere, one value")
        old = self.ret or tuple(ks)
        if any(U64 in (a, b) and a != b for a, b in zip(old, ks)):
            self.fail(s, "returning a uint64 and another type in one place")
        self.ret = tuple(REAL if REAL in (a, b) else a for a, b in zip(old, ks))

    def assign_call_tuple(self, s, targets, call, ind):
        """``a, b = f(...)`` of a function that returns ``a, b``: f writes them through pointers to temporaries,
        then the targets (plain names) are assigned left to right."""
        fn = self.callee(call)
        if not callable(fn) or isinstance(fn, _Extern):
            self.fail(s, "a, b = f(...) of other than a translated function")
        for t in targets:
            if not isinstance(t, ast.Name) or self.kinds.get(t.id) not in SCALARS:
                self.fail(t, "a, b = f(...) into other than plain names of numbers")
        text = self.call(call, several=True)        # translates f: its kinds are now known
        rk = self.tr.funcs[(_py(fn), self.call_sig(call.args))].outs
        if len(rk) != len(targets):
            self.fail(s, f"a, b = f(...) of a function that does not return {len(targets)} values")
        self.loops += 1
        n = self.loops
        outs = ", ".join(f"&_rt{n}_{i}" for i in range(len(targets)))
        head = text[:-1] + ("" if text.endswith("()") else ", ") + outs + ")"
        lines = [ind + "{"] + [ind + f"    {self.tr.ctype(k)} _rt{n}_{i};" for i, k in enumerate(rk)]
        lines.append(ind + f"    {head};")
        lines += [ind + f"    {t.id} = _rt{n}_{i};" for i, t in enumerate(targets)]
        return lines + [ind + "}"]

    def tuple_assign(self, targets, values, ind):
        """``a, b = x, y``: every value first (into temporaries), then the targets left to right, as in Python
        (so ``a, b = b, a`` swaps)."""
        self.loops += 1
        lines = [ind + "{"]
        for i, v in enumerate(values):
            k = self.kind(v)
            if k not in SCALARS:
                self.fail(v, "a tuple assignment of arrays or records")
            lines.append(ind + f"    {self.tr.ctype(k)} _t{self.loops}_{i} = {self.expr(v)};")
        for i, t in enumerate(targets):
            if isinstance(t, ast.Name):
                if self.kinds.get(t.id) not in SCALARS:
                    self.fail(t, f"rebinding array {t.id!r}")
                lines.append(ind + f"    {t.id} = _t{self.loops}_{i};")
            elif isinstance(t, ast.Subscript):
                self._writable(t)
                lines.append(ind + f"    {self.subscript(t)} = _t{self.loops}_{i};")
            else:
                self.fail(t, "assignment target")
        return lines + [ind + "}"]

    def _writable(self, t):
        """Refuse writes into the parameter record (``c.k1[j] = ...``, ``ks = c.ks; ks[0] = ...``)."""
        base = t.value
        while isinstance(base, ast.Subscript):
            base = base.value
        if isinstance(base, ast.Attribute) and self.rec_kind(base.value) is not None:
            self.fail(t, f"a write into the parameter {base.attr!r} (parameters are read-only)")
        if isinstance(base, ast.Name) and base.id in self.readonly:
            self.fail(t, f"a write into {base.id!r}, a view of a parameter (parameters are read-only)")

    def assign(self, t, v, ind):
        if isinstance(t, ast.Name):
            if t.id in self.params and self.kinds[t.id] not in SCALARS:
                self.fail(t, f"rebinding the parameter {t.id!r}")
            if isinstance(v, ast.Call) and self.callee(v) in ("np.empty", "np.zeros"):
                if t.id in self.arrays:
                    self.fail(t, f"rebinding array {t.id!r}")
                if len(v.args) != 1 or self.kind(v.args[0]) != INT:
                    self.fail(v, "np.empty / np.zeros other than of one integer length")
                n = self.expr(v.args[0])
                self.arrays[t.id] = n
                self.kinds[t.id] = ARRAY
                fill = [ind + f"for (int _i = 0; _i < {n}; _i++) {t.id}[_i] = 0;"] if self.callee(v) == "np.zeros" else []
                return [ind + f"{self.tr.real} {t.id}[{n}];"] + fill
            if isinstance(v, ast.Call) and self.callee(v) == "reshape":
                if t.id in self.arrays:
                    self.fail(t, f"rebinding array {t.id!r}")
                base, blen = self.array_ref(v.func.value)
                shape = v.args[0].elts if len(v.args) == 1 and isinstance(v.args[0], ast.Tuple) else v.args
                if len(shape) != 2:
                    self.fail(v, "a reshape to other than two dimensions")
                self.strides[t.id] = self.expr(shape[1])
                self.rows[t.id] = self.expr(shape[0])
                self.arrays[t.id] = blen
                self.kinds[t.id] = ARRAY
                return [ind + f"{self.tr.real} *{t.id} = {base}; (void){t.id};"]
            k = self.kind(v)
            if isinstance(k, Rec):                    # q = c.nominal: a pointer to the nested record
                if t.id in self.arrays or (isinstance(self.kinds.get(t.id), Rec) and self.kinds[t.id] != k):
                    self.fail(t, f"rebinding {t.id!r}")
                self.arrays[t.id] = ""
                return [ind + f"{k.ctype} *{t.id} = {self.rec_ptr(v)}; (void){t.id};"]
            if k == ARRAY and t.id not in self.arrays:
                a = self.view(v)                      # a named view: ks = c.ks, P = c.K, row = c.K[i], w = a[i:j]
                self.kinds[t.id] = ARRAY
                root = v
                while isinstance(root, ast.Subscript):
                    root = root.value
                if (isinstance(root, ast.Attribute) and self.rec_kind(root.value) is not None) or \
                        (isinstance(root, ast.Name) and root.id in self.readonly):
                    self.readonly.add(t.id)
                if isinstance(v, ast.Subscript) and isinstance(v.slice, ast.Slice):
                    self.arrays[t.id] = f"{t.id}_len"
                    return [ind + f"{self.tr.real} *{t.id} = {a.ptr}; {self.tr.length} {t.id}_len = {a.length}; "
                                  f"(void){t.id}_len;"]
                self.shapes[t.id] = a.shape
                self.arrays[t.id] = a.length
                if len(a.shape) == 2 and a.nested:    # a pointer to the rows of a record matrix: P[i][j]
                    self.nested.add(t.id)
                    return [ind + f"{self.tr.real} (*{t.id})[{a.shape[1]}] = {a.ptr}; (void){t.id};"]
                return [ind + f"{self.tr.real} *{t.id} = {a.ptr}; (void){t.id};"]
            if self.kinds.get(t.id) == ARRAY or isinstance(self.kinds.get(t.id), Rec):
                self.fail(t, f"rebinding array {t.id!r}")
            return [ind + f"{t.id} = {self.expr(v)};"]
        if isinstance(t, ast.Subscript):
            self._writable(t)
            return [ind + f"{self.subscript(t)} = {self.expr(v)};"]
        if isinstance(t, ast.Attribute):
            self.fail(t, f"an assignment to the attribute {t.attr!r}")
        self.fail(t, "assignment target")


# ---------------------------------------------------------------------- parameter record -> C struct
def _snake(name: str) -> str:
    out = []
    for i, ch in enumerate(name):
        if ch.isupper() and i and (not name[i - 1].isupper() or (i + 1 < len(name) and name[i + 1].islower())):
            out.append("_")
        out.append(ch.lower())
    return "".join(out)


@dataclass
class _Record:
    """The C declaration of a component's parameter record: struct typedefs (innermost first), the enumerations
    of its enum fields, the :class:`Rec` kind of the top struct and its designated initialiser."""

    tr: Translator
    base: str
    structs: list = field(default_factory=list)        # (ctype, text, dtype)
    enum_text: list = field(default_factory=list)
    leaves: list = field(default_factory=list)         # (C member designator, numpy offset, bytes) of every scalar

    def build(self, obj, dt: np.dtype, ctype: str, path: str = "", offset: int = 0) -> Rec:
        from ..component import Declared, declared_fields
        tr, R = self.tr, self.tr.real
        enums = dict((n, a) for n, (k, a) in declared_fields(type(obj)) if k == "enum") if isinstance(obj, Declared) \
            else {}
        kinds, lines = [], []
        for name in dt.names:
            sub, off = dt.fields[name][:2]
            where = f"{path}{name}"
            if sub.names is not None:
                child = getattr(obj, name, None)
                cls = type(child).__name__ if isinstance(child, Declared) else name
                ct = self._struct_name(_snake(cls), sub)
                k = self.build(child, sub, ct, where + ".", offset + off)   # a struct type already declared is reused
                kinds.append((name, k))
                lines.append(f"    {ct} {name};")
                continue
            if sub.subdtype is not None:
                bdt, shape = sub.subdtype
                if bdt != np.float64:
                    raise CodegenError(f"parameter `{where}`: arrays of {bdt} are not supported (only float64)")
                if 0 in shape or len(shape) > 2:
                    raise CodegenError(f"parameter `{where}`: shape {shape} has no C array (an empty or >2-D array)")
                kinds.append((name, Arr(tuple(int(d) for d in shape))))
                lines.append(f"    {R} {name}{''.join(f'[{d}]' for d in shape)};")
                for idx in np.ndindex(*shape):
                    flat = int(np.ravel_multi_index(idx, shape)) if shape else 0
                    self.leaves.append((where + "".join(f"[{i}]" for i in idx), offset + off + 8 * flat, 8))
                continue
            if sub == np.float64:
                kinds.append((name, REAL))
                lines.append(f"    {R} {name};")
            elif sub == np.int64:
                kinds.append((name, INT))
                note = f"  /* enum {self._enum(enums[name])} */" if name in enums else ""
                lines.append(f"    long long {name};{note}")
            elif sub == np.bool_:
                kinds.append((name, INT))
                lines.append(f"    unsigned char {name};")
            else:
                raise CodegenError(f"parameter `{where}`: dtype {sub} is not supported")
            self.leaves.append((where, offset + off, sub.itemsize))
        rec = Rec(ctype, tuple(kinds))
        if all(c != ctype for c, _, _ in self.structs):
            self.structs.append((ctype, "typedef struct {\n" + "\n".join(lines) + f"\n}} {ctype};", dt))
        return rec

    def __post_init__(self):
        self._enums = {}

    def _struct_name(self, stem: str, dt) -> str:
        name, i = f"{self.base}_{stem}", 2
        while any(c == name and d != dt for c, _, d in self.structs) or name == f"{self.base}_params" \
                or name == f"{self.base}_state":
            name, i = f"{self.base}_{stem}_{i}", i + 1
        return name

    def _enum(self, cls) -> str:
        """The C enumeration of IntEnum ``cls`` (declared once); registers its constants with the translator."""
        if cls not in self._enums:
            prefix = f"{self.base.upper()}_{_snake(cls.__name__).upper()}"
            self.tr.enums[cls] = prefix
            tag = f"{self.base}_{_snake(cls.__name__)}"
            body = ", ".join(f"{prefix}_{m.name} = {int(m)}" for m in cls)
            self.enum_text.append(f"enum {tag} {{ {body} }};")
            self._enums[cls] = tag
        return f"{self._enums[cls]}"

    def initialiser(self, obj, value, dt: np.dtype, ind: str = "    ") -> str:
        from ..component import Declared, declared_fields
        enums = dict((n, a) for n, (k, a) in declared_fields(type(obj)) if k == "enum") if isinstance(obj, Declared) \
            else {}
        parts = []
        for name in dt.names:
            sub = dt.fields[name][0]
            v = value[name]
            if sub.names is not None:
                inner = self.initialiser(getattr(obj, name, None), v, sub, ind + "    ")
                parts.append(f"{ind}.{name} = {{\n{inner}\n{ind}}}")
            elif sub.subdtype is not None:
                parts.append(f"{ind}.{name} = {self._array_init(np.asarray(v))}")
            elif name in enums:
                parts.append(f"{ind}.{name} = {self.tr.enum_member(enums[name](int(v)))}")
            else:
                x = v.item() if hasattr(v, 'item') else v
                if sub.kind in "iu" and not self.tr.holds(int(x)):
                    raise CodegenError(f"`{name}` = {x}: an integer parameter beyond the generated code's C int "
                                       f"(32 bits), which its locals would wrap. Fix: a value within +-2**31, or a "
                                       f"float field")
                parts.append(f"{ind}.{name} = {self.tr.const(x)}")
        return ",\n".join(parts)

    def _array_init(self, a: np.ndarray) -> str:
        if a.ndim == 1:
            return "{" + ", ".join(self.tr.const(float(x)) for x in a) + "}"
        return "{" + ", ".join(self._array_init(row) for row in a) + "}"


# ---------------------------------------------------------------------- controller files
def _plain_number(v: float, precision: str) -> str:
    """A ``#define``'s value as a plain decimal any header parser reads (no ``f`` suffix): for float32 the
    float nearest ``v``, written with the digits that give exactly that float back through a double."""
    x = float(np.float32(v)) if precision == "float32" else float(v)
    s = repr(x)
    return s if ("e" in s or "." in s) else s + ".0"


def _ts_comment(v: float, precision: str) -> str:
    return f"/* the controller period, {float(v)!r} s, as the nearest float */\n" if precision == "float32" else ""


def check_c_name(field: str, name) -> str:
    """``name`` where it is a C identifier (ASCII letters, digits and _, not first a digit), else an error naming
    ``field`` (the files and every symbol of generated code are named by it)."""
    from .._validate import fail
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()):
        fail(field, name, "is not a C identifier", "give letters, digits and _, not starting with a digit")
    return name


def generate(controller, *, Ts: float, ny: int | None = None, nr: int | None = None, precision: str = "float64",
             name: str | None = None):
    """(header, source) of a self-contained C99 translation of ``controller`` at period ``Ts``.

    The sizes come from the controller: ``nu``, ``nz``, ``ny`` (the measurement it reads) and ``nr``
    (the reference it reads; 0 for a law without one). ``ny`` / ``nr`` may be given for a law that
    does not declare them, or to pick one of the reference lengths it accepts.
    """
    from .._validate import choice, count, positive
    choice("precision", precision, ("float64", "float32"))
    positive("Ts", Ts)
    if name is not None:
        check_c_name("name", name)
    ny = None if ny is None else count("ny", ny, minimum=0)
    nr = None if nr is None else count("nr", nr, minimum=0)
    tr = Translator(precision)
    cls = type(controller)
    given_ny, given_nr = ny, nr
    nu, nz, ny, nr = law_sizes(controller, ny, nr)
    base = name or cls.__name__.lower()
    P, R = base.upper(), tr.real
    rec = _Record(tr, base)
    record = controller.pack()
    unproven, reads_r = _sizes_checked(controller, record, ny, nr, given_ny, given_nr)
    kind = rec.build(controller, record.dtype, f"{base}_params")
    init_fn, step_fn = (_py(cls.slot_function(s)) for s in ("init", "step"))
    from ..engine.contract import translator_kinds
    sig_init, sig_step = translator_kinds("ctrl_init", kind), translator_kinds("ctrl_step", kind)
    fi = tr.function(init_fn, sig_init, top=True)
    fs = tr.function(step_fn, sig_step, top=True)
    structs = "\n".join(text for _, text, _ in rec.structs)
    enums = ("\n".join(rec.enum_text) + "\n") if rec.enum_text else ""
    layout = (f"the layout of {cls.__name__}.record_dtype(), {record.dtype.itemsize} bytes" if precision == "float64"
              else "reals in float: the float32 build does not have the float64 record's layout")
    header = f"""/* Generated by robustctl {_version()} from {cls.__module__}.{cls.__name__}: do not edit.
 * C99, no dynamic memory, needs only math.h. Precision: {precision}.
 * Call {base}_init once with the first measurement (it writes every entry of the state, as Python's
 * init does: the state needs no zeroing), then {base}_step every {Ts!r} s.
 * u: {P}_NU values, in a buffer kept from call to call (an entry the law does not write keeps its value: start
 * it at zero, as the engine does); y: {P}_NY values; r: {P}_NR values{' (the law reads no reference: r may be NULL)' if nr == 0 and not reads_r else ''}.{_unproven_note(unproven)} */
#ifndef {P}_H
#define {P}_H
#define {P}_NU {nu}
#define {P}_NZ {nz}
#define {P}_NY {ny}
#define {P}_NR {nr}
{_ts_comment(Ts, precision)}#define {P}_TS {_plain_number(Ts, precision)}
{enums}
/* the parameters of {cls.__name__}, field by field ({layout}) */
{structs}
typedef struct {{ {R} z[{max(nz, 1)}]; }} {base}_state;
void {base}_init({base}_state *s, {R} t, const {R} *y, const {R} *r);
void {base}_step({base}_state *s, {R} t, const {R} *y, const {R} *r, {R} *u);
/* the compiled-in parameters (read-only) */
const {base}_params *{base}_parameters(void);
#endif
"""
    stdint = "#include <stdint.h>\n" if tr.u64 else ""
    src = f"""/* Generated by robustctl {_version()} from {cls.__module__}.{cls.__name__}: do not edit. */
#include <math.h>
{stdint}#include "{base}.h"

/* gains and nominal model, as in {cls.__name__}.pack() */
static const {base}_params {P}_PARAMS = {{
{rec.initialiser(controller, record[0], record.dtype)}
}};

const {base}_params *{base}_parameters(void) {{
    return &{P}_PARAMS;
}}

{tr.source()}

void {base}_init({base}_state *s, {R} t, const {R} *y, const {R} *r) {{
    int i;
    for (i = 0; i < {max(nz, 1)}; i++) s->z[i] = 0;    /* as Python: the state starts at zero, then init */
    {fi.name}(t, ({R} *)y, {P}_NY, ({R} *)r, {P}_NR, ({base}_params *)&{P}_PARAMS, s->z, {P}_NZ);
}}

void {base}_step({base}_state *s, {R} t, const {R} *y, const {R} *r, {R} *u) {{
    {R} znew[{max(nz, 1)}];
    int i;
    for (i = 0; i < {P}_NZ; i++) znew[i] = s->z[i];
    {fs.name}(t, ({R}){P}_TS, ({R} *)y, {P}_NY, ({R} *)r, {P}_NR, ({base}_params *)&{P}_PARAMS, s->z, {P}_NZ, u, {P}_NU, znew, {P}_NZ);
    for (i = 0; i < {P}_NZ; i++) s->z[i] = znew[i];
}}
"""
    return header, src


def _sizes_checked(controller, record, ny: int, nr: int, given_ny, given_nr) -> tuple[list, bool]:
    """The law's code against the sizes of the generated C (:mod:`robustctl.engine.footprint`): an index past
    y, r, z or u is refused; returns (the indices it cannot bound, whether the code reads r at all)."""
    from ..engine.footprint import check, law_fixes, law_parts, sites
    cn = type(controller).__name__
    y_origin = f"codegen was given ny = {ny}" if given_ny is not None else f"{cn} declares ny = {ny}"
    r_origin = (f"codegen was given nr = {nr}" if given_nr is not None else
                (f"{cn} declares nr = {nr}" if controller.nr is not None else f"{cn} declares no reference"))
    y_fix, r_fix = law_fixes(controller)
    parts = law_parts(controller, record, y_origin, r_origin,
                      lambda k, a: y_fix(k) + f" (codegen: --ny {k})", lambda k, a: r_fix(k) + f" (codegen: --nr {k})")
    sizes = {"ny": ny, "nr": nr, "nz": int(controller.nz), "nu": int(controller.nu)}
    unproven = check(parts, sizes)
    reads_r = any(s.arg == "r" for part in parts for s in sites(part.fn, part.slot, sizes, record, part.where))
    return unproven, reads_r


def _unproven_note(unproven) -> str:
    if not unproven:
        return ""
    from ..engine.footprint import unproven_text
    return ("\n * Indices robustctl cannot bound from the code (give buffers of at least these sizes and check them): "
            + unproven_text(unproven).replace("*/", "* /") + ".")


def record_layout(controller, name: str | None = None):
    """(C member designator, offset, size) of every scalar of ``controller``'s record, as the C struct of
    :func:`generate` names them (the layout test compares them with ``offsetof``)."""
    rec = _Record(Translator(), name or type(controller).__name__.lower())
    rec.build(controller, controller.pack().dtype, "params")
    return rec.leaves


def law_sizes(controller, ny: int | None = None, nr: int | None = None) -> tuple[int, int, int, int]:
    """(nu, nz, ny, nr) of the generated law: the controller's own, ``ny`` / ``nr`` checked against them."""
    from .._validate import fail
    cls = type(controller)
    ny = _size("ny", controller.ny, ny, cls)
    acc = controller.accepts_reference
    if nr is None:
        nr = int(controller.nr or 0)
    elif acc is not None and int(nr) not in acc:
        fail("nr", nr, f"{cls.__name__} reads a reference of {' or '.join(map(str, acc))} values",
             f"give nr in {acc} (or leave it out: {controller.nr or 0})")
    return int(controller.nu), int(controller.nz), ny, int(nr)


def _size(field: str, declared, given, cls) -> int:
    from .._validate import fail
    if declared is None and given is None:
        fail(field, None, f"{cls.__name__} does not declare `{field}`", f"give {field}=...")
    if declared is not None and given is not None and int(given) != int(declared):
        fail(field, given, f"{cls.__name__} reads {field} = {declared}", f"give {field}={declared} or leave it out")
    return int(declared if declared is not None else given)


def _version():
    from .. import __version__
    return __version__
