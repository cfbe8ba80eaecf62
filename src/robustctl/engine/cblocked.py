"""The blocked kernel built as C: the generated module's Python (lane functions and ``run_blocks``) in C.

:mod:`.lanes` rewrites the component functions into lane form and :mod:`.blockgen` writes the time
loop around them, as Python for numba (:mod:`.blocked`). This module translates that generated
Python, statement for statement, into C99 that gcc vectorises (the loops over a block's lanes carry
``#pragma omp simd``), around :data:`RUNTIME` (the structs of the entry, an aligned allocation) and :mod:`.vmath`
and the noise generator ``blocked._lane_normals`` translated to C by :mod:`robustctl.codegen.c` (:func:`_translated`). It translates *generated* code only: the subset of Python a
component may use is defined once, by what :mod:`.lanes` (and, for the scalar kernel and hardware,
:mod:`robustctl.codegen.c`) accept; what comes out of them is the small, regular language handled
here (flat arrays indexed by row and lane, scalars, calls of generated functions, the engine's
helpers). Anything else raises :class:`Untranslatable`, and the numba build runs.

**Bits.** Both builds compile every operation as written: no contraction into fused multiply-adds
(gcc ``-ffp-contract=off``, numba without fast-math), the fused multiply-adds of :mod:`.vmath`
written out as ``fma``, divisions as divisions, numba's ``min``/``max``, floor division and modulo,
and powers as numba computes them (:data:`robustctl.codegen.c.HELPERS`). So the C build gives the
numba build's bits (tested in ``tests/test_cblocked.py``); the vector width gcc picks changes none.
"""
from __future__ import annotations

import ast
import enum
import functools
import itertools
import math

import numpy as np

from ..codegen.c import HELPERS, real_pow, unary_or_compare

from .blockgen import W      # lanes per block


#: keep lane-private block buffers in the lane loops' locals (see :meth:`_Body.private_buffers`); False
#: translates every buffer as the block's rows (``benchmarks/bench_private.py`` compares the two)
PRIVATE = True


class Untranslatable(Exception):
    """A construct of the generated module outside what this translator handles (the numba build runs)."""


class _NotPrivate(Untranslatable):
    """A use of a lane-private buffer the private translation does not handle: translated again with every
    buffer in the block (see :meth:`_Body.private_buffers`)."""


F, I, B, U = "double", "long long", "int", "uint64_t"          # scalar types
#: element types: "b" a flag per lane (8 bytes, as the doubles beside it: a byte array in a lane loop makes
#: gcc pick 64 lanes per vector and give up), "c" numpy's bool (the flagged blocks, from Python)
_PTR = {"f": "double", "i": "long long", "u": "uint64_t", "b": "long long", "c": "unsigned char"}


class P:
    """A pointer type: ``P("f")`` a double array (a row view of a block buffer, a parameter table, a row of
    the reference table), with its length where the translation needs it (``n``: a C expression).
    ``private``: one lane's rows of a block buffer, a local array of the lane loop (``n`` rows, indexed by
    row only; see :meth:`_Body.private_buffers`)."""

    def __init__(self, elem: str, n: str | None = None, private: bool = False):
        self.elem, self.n, self.private = elem, n, private

    def __eq__(self, o):
        return isinstance(o, P) and (o.elem, o.n, o.private) == (self.elem, self.n, self.private)

    def __hash__(self):
        return hash(("P", self.elem, self.n, self.private))

    def __repr__(self):
        return f"P({self.elem}{', private' if self.private else ''})"


#: vmath's functions in C (cvmath.source(), translated from vmath); sqrt is IEEE in both
_NATIVE = {"vcos": "rc_vcos", "vsin": "rc_vsin", "vcos_small": "rc_vcos_small", "vsin_small": "rc_vsin_small",
           "vcos_safe": "rc_vcos_safe", "vsin_safe": "rc_vsin_safe", "vlog": "rc_vlog", "vlog_safe": "rc_vlog",
           "vsqrt": "sqrt", "vsqrt_safe": "sqrt", "vsign": "rc_vsign", "vsign_safe": "rc_vsign"}

#: the math module's functions numba calls in the C library (lanes.py has made cos, sin, log, sqrt vmath's)
_LIBM = {f"math.{n}" for n in ("tan", "tanh", "cosh", "sinh", "exp", "atan", "asin", "acos", "fabs", "log10",
                               "log1p", "expm1", "atan2", "copysign", "hypot", "pow")}

#: run_blocks' arguments and what they are in C
_ARGS = {"tab": "tab", "X0": "X0", "seeds": "seeds", "cfg": "cfg", "rtab": "rtab", "out": "out",
         "check": B, "flagged": P("c"), "b0": I, "b1": I}
_CFG = {"t0": F, "Ts": F, "div_lim": F, "nsteps": I, "nsub": I, "rec_every": I, "delay": I, "noise_every": I,
        "noise_std": P("f"), "meas_std": P("f"), "umin": P("f"), "umax": P("f"), "rate": P("f")}
#: the blocked template's own constants the loop names (blocked._MSEED: the measurement noise's seed offset)
_ENGINE_CONST = {"_MSEED": "0x5DEECE66DULL"}
_OUT3 = ("x", "u", "v", "r", "z")
_KEYWORDS = {"auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum",
             "extern", "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return",
             "short", "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void",
             "volatile", "while", "fma", "sqrt", "fabs", "isfinite", "INFINITY", "NAN"}


def _table(v) -> bool:
    """``tab.F_p`` (``tab.I_c`` ...): one of run_blocks' parameter tables."""
    return isinstance(v, ast.Attribute) and isinstance(v.value, ast.Name) and v.value.id == "tab"


def _cname(n: str) -> str:
    return n + "_" if n in _KEYWORDS else n


def _unify(a, b):
    if a is None:
        return b
    if b is None or a == b:
        return a
    if isinstance(a, P) and isinstance(b, P) and (a.private or b.private):
        raise _NotPrivate(f"a name bound to both {a} and {b}")
    if isinstance(a, P) or isinstance(b, P):
        raise Untranslatable(f"a name bound to both {a} and {b}")
    if F in (a, b):
        return F
    if U in (a, b):
        raise Untranslatable("an unsigned integer mixed with another type")
    return I                                  # int and bool


def _unify_all(ts):
    """The one type of several (None while one is not known yet)."""
    if any(t is None for t in ts):
        return None
    out = None
    for t in ts:
        out = _unify(out, t)
    return out


def _const(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (int, np.integer)):
        if not -2 ** 63 < int(v) < 2 ** 63:
            raise Untranslatable(f"the integer {int(v)} does not fit 64 bits")
        return f"{int(v)}LL" if abs(int(v)) > 2 ** 31 - 1 else str(int(v))
    s = repr(float(v))
    if s in ("inf", "-inf", "nan"):
        return {"inf": "INFINITY", "-inf": "(-INFINITY)", "nan": "NAN"}[s]
    if "e" not in s and "." not in s:
        s += ".0"
    return s


def _ctype(t) -> str:
    if isinstance(t, P):
        return _PTR[t.elem] + " *"
    return t


class _Module:
    """The generated module's functions (by name) and globals; translations made on demand, per signature."""

    def __init__(self, text: str, glob: dict, status):
        self.tree = ast.parse(text)
        self.defs = {n.name: n for n in self.tree.body if isinstance(n, ast.FunctionDef)}
        self.glob, self.status = glob, status
        self.done: dict = {}           # (name, sig) -> (C name, return type)
        self.texts: list = []
        self.helpers: list = []
        self.busy: set = set()
        self.count = 0
        self.seen: dict = {}           # id(BinOp or AugAssign node) -> {(operand types)} over every signature
        self.private = True            # lane loops keep their private buffers in locals (see _Body.private_buffers)
        self.uses: dict = {}           # (function, parameter) -> (reads it, rows it writes first): _param_use

    def helper(self, name: str) -> str:
        if name not in self.helpers:
            self.helpers.append(name)
        return f"rc_{name}"

    def function(self, name: str, sig: tuple):
        key = (name, sig)
        if key in self.busy:
            raise Untranslatable(f"{name} calls itself")
        if key not in self.done:
            self.busy.add(key)
            self.count += 1                     # one number per translation (a name and its signature)
            cname = f"{name}_{self.count}"
            body = _Body(self, self.defs[name], sig)
            text, ret = body.render(cname)
            self.busy.discard(key)
            self.done[key] = (cname, ret)
            self.texts.append(text)
        return self.done[key]


class _Body:
    """One generated function in C: its names' types inferred from assignments (int and float unify to
    float, as numba types them), its statements translated one by one."""

    def __init__(self, mod: _Module, tree: ast.FunctionDef, sig: tuple):
        self.mod, self.tree = mod, tree
        self.params = [a.arg for a in tree.args.args]
        if len(sig) != len(self.params):
            raise Untranslatable(f"{tree.name} called with {len(sig)} arguments")
        self.types: dict = dict(zip(self.params, sig))
        self.top = tree.name == "run_blocks"
        self.local_arrays: dict = {}           # name -> (elem, size) fixed arrays (np.empty(n), _zeros64(n))
        self.heap: dict = {}                   # name -> elem: arrays of a run-time size (freed at the end)
        self.ret = None
        self.in_simd = False
        self.ntmp = 0
        self._loads = None
        self.private = None                    # run_blocks: buffer -> rows, private to every lane loop using it
        self.lane = "l" if self.top else "_rc_j"
        for _ in range(100):                    # to a fixed point (a name used before its later assignment)
            before = dict(self.types)
            self._infer(tree.body)
            if before == self.types:
                break

    # ------------------------------------------------------------------ types
    def fail(self, node, what):
        raise Untranslatable(f"{self.tree.name}, line {getattr(node, 'lineno', '?')}: {what}: "
                             f"{ast.unparse(node)[:120]}")

    def _bind(self, name, t):
        if name in self.params and self.types.get(name) is not None and isinstance(t, P) != isinstance(
                self.types[name], P):
            raise Untranslatable(f"{self.tree.name}: parameter {name} rebound")
        self.types[name] = _unify(self.types.get(name), t)

    def _infer(self, body):
        for s in body:
            if isinstance(s, ast.Assign):
                for tgt in s.targets:
                    self._infer_target(tgt, s.value)
            elif isinstance(s, ast.AugAssign) and isinstance(s.target, ast.Name):
                self._bind(s.target.id, _unify(self.type(s.target, soft=True), self.type(s.value, soft=True)))
            elif isinstance(s, ast.For):
                if isinstance(s.target, ast.Name):
                    self._bind(s.target.id, I)
                self._infer(s.body)
            elif isinstance(s, (ast.If, ast.While)):
                self._infer(s.body)
                self._infer(s.orelse)
            elif isinstance(s, ast.Return) and s.value is not None:
                t = self.type(s.value, soft=True)
                if t is not None:
                    self.ret = _unify(self.ret, B if t == B else t)

    def _infer_target(self, tgt, value):
        if isinstance(tgt, ast.Name):
            t = self.type(value, soft=True)
            if t is not None:
                self._bind(tgt.id, t)
        elif isinstance(tgt, ast.Tuple):
            if not (isinstance(value, ast.Tuple) and len(value.elts) == len(tgt.elts)):
                self.fail(tgt, "a tuple assignment from something other than a tuple of the same length")
            for a, b in zip(tgt.elts, value.elts):
                self._infer_target(a, b)

    def _glob(self, name):
        if name in self.mod.glob:
            return self.mod.glob[name]
        return _MISSING

    def type(self, e, soft=False):
        """The C type of expression ``e`` (None when ``soft`` and a name is not typed yet)."""
        if isinstance(e, ast.Constant):
            if isinstance(e.value, bool):
                return B
            if isinstance(e.value, int):
                return I
            if isinstance(e.value, float):
                return F
            self.fail(e, "a constant")
        if isinstance(e, ast.Name):
            if e.id in self.types:
                return self.types[e.id]
            if e.id in self.local_arrays:
                return P(self.local_arrays[e.id][0], str(self.local_arrays[e.id][1]))
            if e.id in _ENGINE_CONST:
                return U
            g = self._glob(e.id)
            if isinstance(g, bool):
                return B
            if isinstance(g, enum.IntEnum) or isinstance(g, (int, np.integer)):
                return I
            if isinstance(g, (float, np.floating)):
                return F
            if soft:
                return None
            self.fail(e, "an unknown name")
        if isinstance(e, ast.Attribute):
            if self._math(e) is not None:
                return F
            if isinstance(e.value, ast.Name) and e.value.id == "cfg":
                return _CFG[e.attr]
            if self._enum(e) is not None:
                return I
            self.fail(e, "an attribute")
        if isinstance(e, ast.BinOp):
            a, b = self.type(e.left, soft), self.type(e.right, soft)
            if a is None or b is None:
                return None
            if isinstance(e.op, ast.Div):
                return F
            if isinstance(e.op, ast.BitXor):
                return U
            if isinstance(e.op, ast.Pow):
                return I if (a, b) == (I, I) else F
            return F if F in (a, b) else I
        if isinstance(e, ast.UnaryOp):
            if isinstance(e.op, ast.Not):
                return B
            t = self.type(e.operand, soft)
            return I if t == B else t
        if isinstance(e, (ast.Compare,)):
            return B
        if isinstance(e, ast.BoolOp):
            ts = [self.type(v, soft) for v in e.values]
            return B if all(t == B for t in ts) else _unify_all(ts)
        if isinstance(e, ast.IfExp):
            a, b = self.type(e.body, soft), self.type(e.orelse, soft)
            if a is None or b is None:
                return a or b
            return _unify(a, b)
        if isinstance(e, ast.Subscript):
            return self._subscript_type(e, soft)
        if isinstance(e, ast.Call):
            return self._call_type(e, soft)
        self.fail(e, type(e).__name__)

    def _math(self, e):
        """The value of ``math.pi`` (``inf``, ``e``, ``tau``; also through a global alias of the module), else None."""
        if isinstance(e.value, ast.Name) and e.attr in ("pi", "inf", "e", "tau", "nan"):
            base = e.value.id
            g = self._glob(base)
            if base in ("math", "np") or g is math or g is np:
                return getattr(math, e.attr)
        return None

    def _enum(self, e):
        if isinstance(e, ast.Attribute) and isinstance(e.value, ast.Name):
            if e.value.id == "Status":
                return int(getattr(self.mod.status, e.attr))
            g = self._glob(e.value.id)
            if isinstance(g, type) and issubclass(g, enum.IntEnum):
                return int(getattr(g, e.attr))
        return None

    def _subscript_type(self, e, soft):
        v = e.value
        if isinstance(v, ast.Attribute) and isinstance(v.value, ast.Name) and v.value.id == "out":
            return {"status": I}.get(v.attr, F)
        if isinstance(v, ast.Attribute) and v.attr == "shape":
            return I
        if _table(v):
            return F if v.attr.startswith("F_") else I
        if isinstance(v, ast.Name):
            if v.id == "X0":
                return F
            if v.id == "rtab":
                return P("f", "RC_NR")                  # a row of the reference table: nr values
            if v.id == "seeds":
                return U
            t = self.type(v, soft)
            if t is None:
                return None
            if isinstance(t, P):
                if isinstance(e.slice, ast.Slice):
                    if t.private:
                        raise _NotPrivate(f"{self.tree.name}: a slice of {v.id}")
                    sl = e.slice
                    lo, hi = self._number(sl.lower) if sl.lower else 0.0, self._number(sl.upper) if sl.upper else None
                    return P(t.elem, None if hi is None or lo is None else str(int(hi - lo)))
                return {"f": F, "i": I, "u": U, "b": B, "c": B}[t.elem]
        self.fail(e, "a subscript")

    def _call_type(self, e, soft):
        fn = self._callee(e)
        if fn in ("np.int64", "int", "len"):
            return I
        if fn == "np.uint64":
            return U
        if fn in ("float", "_fma") or fn in _NATIVE:
            return F
        if fn in ("math.isfinite", "fp_flag_clear", "any_positive", "any_finite_rate"):
            return B
        if fn in ("math.floor", "math.ceil"):
            return I                                    # numba's are int64, as Python's
        if fn in _LIBM:
            return F
        if fn in ("math.isnan", "math.isinf"):
            return B
        if fn in ("abs",):
            t = self.type(e.args[0], soft)
            return I if t == B else t
        if fn in ("min", "max"):
            return _unify_all([self.type(a, soft) for a in e.args])
        if fn == "_zeros64":
            return P({"_F64": "f", "_I64": "i", "_U64": "u"}[e.args[1].id])
        if fn == "_all_alive":
            return P("b")
        if fn in ("np.empty", "np.zeros"):
            return P(self._dtype(e))
        if fn == "_lane_normals":
            return None
        if fn in self.mod.defs:
            sig = tuple(self.type(a, soft) for a in e.args)
            if any(t is None for t in sig):
                return None
            return self.mod.function(fn, sig)[1]
        self.fail(e, "a call")

    def _dtype(self, call) -> str:
        """The element of ``np.empty(n[, dtype])`` / ``np.zeros``: "f" (float64, the default) or "i" (int64)."""
        given = call.args[1] if len(call.args) > 1 else next((k.value for k in call.keywords if k.arg == "dtype"), None)
        if given is None:
            return "f"
        name = ast.unparse(given)
        tail = name.rsplit(".", 1)[-1]
        if tail in ("float64", "float_", "double") or name == "float":
            return "f"
        if tail in ("int64", "int_") or name == "int":
            return "i"
        self.fail(call, "an array of a dtype other than float64 or int64")

    def _callee(self, e) -> str:
        f = e.func
        if isinstance(f, ast.Name):
            return f.id
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
            base = f.value.id
            g = self._glob(base)
            if g is np or base == "np":
                return f"np.{f.attr}"
            if g is math or base == "math":
                return f"math.{f.attr}"
            return f"{base}.{f.attr}"
        self.fail(e, "a call of an expression")

    # ------------------------------------------------------------------ expressions
    def expr(self, e) -> str:
        if isinstance(e, ast.Constant):
            return _const(e.value)
        if isinstance(e, ast.Name):
            if e.id in self.types or e.id in self.local_arrays:
                return _cname(e.id)
            if e.id in _ENGINE_CONST:
                return _ENGINE_CONST[e.id]
            g = self._glob(e.id)
            if isinstance(g, (bool, int, float, np.integer, np.floating)):
                return _const(g)
            self.fail(e, "a name")
        if isinstance(e, ast.Attribute):
            if self._math(e) is not None:
                return _const(self._math(e))
            if isinstance(e.value, ast.Name) and e.value.id == "cfg":    # the shared struct's arrays are const
                return f"((double *)cfg->{e.attr})" if isinstance(_CFG[e.attr], P) else f"cfg->{e.attr}"
            m = self._enum(e)
            if m is not None:
                return str(m)
            self.fail(e, "an attribute")
        if isinstance(e, ast.BinOp):
            return self._binop(e)
        if isinstance(e, (ast.UnaryOp, ast.Compare)):
            return unary_or_compare(e, self.expr, self.fail)
        if isinstance(e, ast.BoolOp):
            if self.type(e) != B:
                self.fail(e, "`and` / `or` giving a value")
            j = " && " if isinstance(e.op, ast.And) else " || "
            return "(" + j.join(self.expr(v) for v in e.values) + ")"
        if isinstance(e, ast.IfExp):
            t = self.type(e)
            a, b = self.expr(e.body), self.expr(e.orelse)
            if t == F:
                a, b = self._as_float(e.body, a), self._as_float(e.orelse, b)
            return f"({self.expr(e.test)} ? {a} : {b})"
        if isinstance(e, ast.Subscript):
            return self._subscript(e)
        if isinstance(e, ast.Call):
            return self._call(e)
        self.fail(e, type(e).__name__)

    def _as_float(self, node, text):
        return text if self.type(node) == F else f"((double){text})"

    def _binop(self, e):
        a, b = self.expr(e.left), self.expr(e.right)
        ta, tb = self.type(e.left), self.type(e.right)
        self.mod.seen.setdefault(id(e), set()).add((ta, tb))
        if isinstance(e.op, ast.Pow):
            return self._pow(e, a, b, ta, tb)
        if isinstance(e.op, ast.Div):
            if ta != F and tb != F:
                a = f"((double){a})"
            return f"({a} / {b})"
        if isinstance(e.op, (ast.FloorDiv, ast.Mod)):
            if ta == F or tb == F:
                if isinstance(e.op, ast.Mod):
                    return f"{self.mod.helper('fmodpy')}({self._as_float(e.left, a)}, {self._as_float(e.right, b)})"
                self.fail(e, "floor division of reals")
            return f"{self.mod.helper('ifloordiv' if isinstance(e.op, ast.FloorDiv) else 'imod')}({a}, {b})"
        if isinstance(e.op, ast.BitXor):
            return f"((uint64_t)({a}) ^ (uint64_t)({b}))"
        op = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}.get(type(e.op))
        if op is None:
            self.fail(e, type(e.op).__name__)
        return f"({a} {op} {b})"

    def _number(self, e):
        if isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.USub):
            v = self._number(e.operand)
            return None if v is None else -v
        if isinstance(e, ast.Constant) and isinstance(e.value, (int, float)) and not isinstance(e.value, bool):
            return float(e.value)
        return None

    def _pow(self, e, a, b, ta, tb):
        """As numba computes it (see robustctl.codegen.c: LLVM's rewrites of pow with a constant operand)."""
        if (ta, tb) == (I, I):
            n = self._number(e.right)
            if n is None or n < 0 or n != int(n):
                self.fail(e, "int ** int other than a non-negative literal")
            return "(" + " * ".join([f"({a})"] * int(n)) + ")" if n else "1"
        if tb == I:
            if self._number(e.right) == 2.0:
                return f"(({a}) * ({a}))"
            return f"{self.mod.helper('powi')}({a}, {b})"
        if ta == I:
            a = f"((double)({a}))"
        return real_pow(a, b, self._number(e.left), self._number(e.right), _const, lambda n: n, self.mod.helper)

    def _subscript(self, e):
        v = e.value
        idx = e.slice
        if isinstance(v, ast.Attribute) and isinstance(v.value, ast.Name) and v.value.id == "out":
            parts = idx.elts if isinstance(idx, ast.Tuple) else [idx]
            ix = [self.expr(p) for p in parts]
            if v.attr in _OUT3 and len(ix) == 3:
                return f"out->{v.attr}[(({ix[0]}) * out->nt + ({ix[1]})) * out->w_{v.attr} + ({ix[2]})]"
            if v.attr == "u_peak" and len(ix) == 2:
                return f"out->u_peak[({ix[0]}) * out->w_u + ({ix[1]})]"
            if v.attr in ("status", "t_fail") and len(ix) == 1:
                return f"out->{v.attr}[{ix[0]}]"
            self.fail(e, "an output")
        if isinstance(v, ast.Attribute) and v.attr == "shape":
            base, k = ast.unparse(v.value), self._number(idx)
            if base == "X0" and k == 0:
                return "N"
            if base == "rtab" and k == 1:
                return "nr"
            if _table(v.value) and k in (0, 1):
                return f"tab->{('rows', 'cols')[int(k)]}_{v.value.attr}"
            t = self.type(v.value)
            if isinstance(t, P) and k == 0:
                return self._length(v.value)
            self.fail(e, "a shape")
        if isinstance(v, ast.Name) and v.id == "X0":
            i, j = idx.elts
            return f"X0[({self.expr(i)}) * RC_NX + ({self.expr(j)})]"
        if _table(v):                           # a parameter table: rows of fields, a column per sample (or one)
            i, j = idx.elts
            return f"tab->{v.attr}[({self.expr(i)}) * tab->cols_{v.attr} + ({self.expr(j)})]"
        if isinstance(v, ast.Name) and v.id == "rtab":
            return f"(rtab + ({self.expr(idx)}) * nr)"
        t = self.type(v) if isinstance(v, ast.Name) else None
        if isinstance(t, P) and t.private:
            return f"{self.expr(v)}[{self._row(e, idx, t)}]"
        if isinstance(idx, ast.Slice):
            if idx.step is not None or idx.lower is None:
                self.fail(e, "a slice")
            return f"({self.expr(v)} + {self.expr(idx.lower)})"
        if not self.top and not self._nonneg(idx):   # numba counts a negative index from the end: so does this
            t = self.type(v)
            n = t.n if isinstance(t, P) else None
            if n is None:
                self.fail(e, "an index that may be negative into an array of unknown length")
            return f"{self.expr(v)}[{self.mod.helper('wrap')}({self.expr(idx)}, {n})]"
        return f"{self.expr(v)}[{self.expr(idx)}]"

    def _row(self, e, idx, t) -> str:
        """The row of a private buffer's flat index ``row * W + lane`` (wrapped where it may be negative)."""
        if not (isinstance(idx, ast.BinOp) and isinstance(idx.op, ast.Add) and isinstance(idx.right, ast.Name)
                and idx.right.id == self.lane):
            raise _NotPrivate(f"{self.tree.name}: {ast.unparse(e)}")
        a = idx.left
        if isinstance(a, ast.Constant) and isinstance(a.value, int) and a.value >= 0 and a.value % W == 0:
            return str(a.value // W)
        if isinstance(a, ast.BinOp) and isinstance(a.op, ast.Mult) and self._number(a.right) == W:
            row = self.expr(a.left)
            return row if self.top or self._nonneg(a.left) else f"{self.mod.helper('wrap')}({row}, {t.n})"
        raise _NotPrivate(f"{self.tree.name}: {ast.unparse(e)}")

    def _nonneg(self, e) -> bool:
        """Whether a lane function's integer index is >= 0 by its form: non-negative literals, the lane
        ``_rc_j``, sums and products of them. Any other index is wrapped as numba does (``rc_wrap``; gcc
        folds it where the value is known after inlining). run_blocks' own indices are never negative."""
        if isinstance(e, ast.Constant):
            return isinstance(e.value, int) and e.value >= 0
        if isinstance(e, ast.Name):
            return e.id == "_rc_j"
        if isinstance(e, ast.BinOp) and isinstance(e.op, (ast.Add, ast.Mult)):
            return self._nonneg(e.left) and self._nonneg(e.right)
        if isinstance(e, ast.Call) and self._callee(e) == "np.int64" and e.args:
            return self._nonneg(e.args[0])
        return False

    def _length(self, name_node):
        n = name_node.id
        t = self.types.get(n)
        if isinstance(t, P) and t.private:
            raise _NotPrivate(f"{self.tree.name}: the length of {n}")
        if isinstance(t, P) and t.n is not None:
            return t.n
        if n in self.heap:
            return f"{n}_len"
        if n in self.local_arrays:
            return str(self.local_arrays[n][1])
        self.fail(name_node, "the length of an array")

    def _call(self, e):
        fn = self._callee(e)
        args = e.args
        if e.keywords:
            self.fail(e, "keyword arguments")
        m = self.mod
        if fn in ("np.int64", "int"):
            return f"((long long)({self.expr(args[0])}))"
        if fn == "np.uint64":
            return f"((uint64_t)({self.expr(args[0])}))"
        if fn == "float":
            return f"((double)({self.expr(args[0])}))"
        if fn in _NATIVE:
            return f"{_NATIVE[fn]}({self._as_float(args[0], self.expr(args[0]))})"
        if fn == "_fma":
            return f"fma({', '.join(self._as_float(a, self.expr(a)) for a in args)})"
        if fn == "abs":
            t = self.type(args[0])
            return f"fabs({self.expr(args[0])})" if t == F else f"{m.helper('iabs')}({self.expr(args[0])})"
        if fn in ("min", "max"):
            if len(args) != 2:
                self.fail(e, f"{fn} of {len(args)} arguments")
            t = self.type(e)
            a, b = (self.expr(x) for x in args)
            if t == F:
                a, b = self._as_float(args[0], a), self._as_float(args[1], b)
            return f"{m.helper(('r' if t == F else 'i') + fn)}({a}, {b})"
        if fn in ("math.isfinite", "math.isnan", "math.isinf"):
            return f"{fn[5:]}({self.expr(args[0])})"
        if fn in ("math.floor", "math.ceil"):          # an int64, converted as LLVM's fptosi does on x86-64
            return f"((long long){fn[5:]}({self._as_float(args[0], self.expr(args[0]))}))"
        if fn in _LIBM:                                 # the C library's, as numba calls it
            if fn == "math.pow":
                ta, tb = self.type(args[0]), self.type(args[1])
                return self._pow(ast.BinOp(args[0], ast.Pow(), args[1]), self.expr(args[0]), self.expr(args[1]), ta, tb)
            return f"{fn[5:]}({', '.join(self._as_float(a, self.expr(a)) for a in args)})"
        if fn == "fp_flag_clear":
            return "rc_fp_flag_clear()"
        if fn in ("any_positive", "any_finite_rate"):
            n = {"noise_std": "RC_ND", "meas_std": "RC_NX", "rate": "RC_NU"}[args[0].id]
            return f"rc_{fn}({self.expr(args[0])}, {n})"
        if fn == "_lane_normals":            # translated by codegen.c: (seed, k, out, its length, n, lane)
            seed, k, out, n, lane = (self.expr(a) for a in args)
            return f"rc_lane_normals({seed}, {k}, {out}, {self._length(args[2])}, {n}, {lane})"
        if fn in m.defs:
            sig = tuple(self.type(a) for a in args)
            cname, _ = m.function(fn, sig)
            return f"{cname}({', '.join(self.expr(a) for a in args)})"
        self.fail(e, "a call")

    # ------------------------------------------------------------------ statements
    def render(self, cname: str):
        lines = self.block(self.tree.body, 1)
        params = []
        for p in self.params:
            t = self.types[p]
            if self.top:
                continue
            params.append(f"{_ctype(t)}{'' if isinstance(t, P) else ' '}{_cname(p)}")
        decl = []
        for n, t in self.types.items():
            if n in self.params or n in self.local_arrays or t is None or (self.top and n in ("N", "nr")):
                continue
            if n in self.heap:
                decl.append(f"    {_ctype(t)}{_cname(n)} = NULL; long long {n}_len = 0;")
            else:
                decl.append(f"    {_ctype(t)}{'' if isinstance(t, P) else ' '}{_cname(n)} = 0;")
        for n, (elem, size) in self.local_arrays.items():
            decl.append(f"    {_PTR[elem]} {_cname(n)}[{size}] __attribute__((aligned(64)));")
        if self.top:
            frees = [f"    free({_cname(n)});" for n in self.heap]
            return ("static int run_blocks_c(const rc_tables *tab, const double *X0, const uint64_t *seeds, "
                    "const rc_cfg *cfg, double *rtab, long long nr, rc_out *out, int check, "
                    "unsigned char *flagged, long long b0, long long b1, long long N) {\n"
                    + "\n".join(decl + lines) + "\n  rc_end:\n" + "\n".join(frees) + "\n    return rc_err;\n}"), None
        ret = "void" if self.ret is None else _ctype(self.ret)
        head = f"static inline __attribute__((always_inline)) {ret} {cname}({', '.join(params) or 'void'})"
        return head + " {\n" + "\n".join(decl + lines) + "\n}", self.ret

    def block(self, body, d) -> list:
        out = []
        for s in body:
            out += self.stmt(s, d)
        return out

    def stmt(self, s, d) -> list:
        ind = "    " * d
        if isinstance(s, ast.Expr):
            if isinstance(s.value, ast.Constant):
                return []
            return [f"{ind}{self.expr(s.value)};"]
        if isinstance(s, ast.Pass):
            return []
        if isinstance(s, ast.Assign):
            out = []
            for tgt in s.targets:
                out += self.assign(tgt, s.value, ind)
            return out
        if isinstance(s, ast.AugAssign):
            self.mod.seen.setdefault(id(s), set()).add((self.type(s.target), self.type(s.value)))
            op = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}.get(type(s.op))
            if op is None:
                return self.assign(s.target, ast.BinOp(s.target, s.op, s.value), ind)
            v = self.expr(s.value)
            if op == "/" and self.type(s.target) != F:
                self.fail(s, "/= on an integer")
            return [f"{ind}{self.target(s.target)} {op}= {v};"]
        if isinstance(s, ast.If):
            out = [f"{ind}if ({self.expr(s.test)}) {{"] + self.block(s.body, d + 1)
            orelse = s.orelse
            while len(orelse) == 1 and isinstance(orelse[0], ast.If):
                out += [f"{ind}}} else if ({self.expr(orelse[0].test)}) {{"] + self.block(orelse[0].body, d + 1)
                orelse = orelse[0].orelse
            if orelse:
                out += [f"{ind}}} else {{"] + self.block(orelse, d + 1)
            return out + [f"{ind}}}"]
        if isinstance(s, ast.For):
            return self.for_(s, d)
        if isinstance(s, ast.Return):
            if self.top:
                self.fail(s, "a return in run_blocks")
            if s.value is None:
                return [f"{ind}return;"]
            v = self.expr(s.value)
            if self.ret == F:
                v = self._as_float(s.value, v)
            return [f"{ind}return {v};"]
        if isinstance(s, ast.Break):
            return [f"{ind}break;"]
        if isinstance(s, ast.Continue):
            return [f"{ind}continue;"]
        self.fail(s, type(s).__name__)

    def target(self, t) -> str:
        if isinstance(t, ast.Name):
            return _cname(t.id)
        if isinstance(t, ast.Subscript):
            return self._subscript(t)
        self.fail(t, "an assignment target")

    def assign(self, t, v, ind) -> list:
        if isinstance(t, ast.Tuple):
            tmps, out = [], []
            self.ntmp += 1                      # names from a counter: the text (the cache key) is the same every run
            for k, (a, b) in enumerate(zip(t.elts, v.elts)):
                ty = self.type(b)
                tmp = f"_rc_t{self.ntmp}_{k}"
                out.append(f"{ind}{_ctype(ty)}{'' if isinstance(ty, P) else ' '}{tmp} = {self.expr(b)};")
                tmps.append((a, tmp))
            for a, tmp in tmps:
                out.append(f"{ind}{self.target(a)} = {tmp};")
            return ["{ind}{{".format(ind=ind)] + ["    " + x for x in out] + [f"{ind}}}"]
        if isinstance(t, ast.Name) and isinstance(v, ast.Call):
            fn = self._callee(v)
            if fn in ("_zeros64", "np.empty", "np.zeros", "_all_alive") or (
                    fn.endswith((".empty", ".zeros")) and self._glob(fn.split(".")[0]) is np):
                return self._array(t.id, fn, v, ind)
        tt = self.types.get(t.id) if isinstance(t, ast.Name) else None
        val = self.expr(v)
        if tt == F or (isinstance(t, ast.Subscript) and self.type(t) == F):
            val = self._as_float(v, val)
        return [f"{ind}{self.target(t)} = {val};"]

    def _array(self, name, fn, call, ind) -> list:
        """An array made in the function: a fixed-size local (zeroed where numba's is) or, for a run-time
        size, a 64-byte aligned allocation freed when the function ends."""
        if fn == "_all_alive":
            self.local_arrays[name] = ("b", W)
            self.types.pop(name, None)
            return [f"{ind}for (int _rc_i = 0; _rc_i < {W}; _rc_i++) {_cname(name)}[_rc_i] = 1;"]
        elem = "f"
        if fn == "_zeros64":
            elem = {"_F64": "f", "_I64": "i", "_U64": "u"}[call.args[1].id]
        else:
            elem = self._dtype(call)
        n = self._number(call.args[0])
        zero = not fn.endswith("empty")
        if n is not None:
            self.local_arrays[name] = (elem, int(n))
            self.types.pop(name, None)
            return [f"{ind}memset({_cname(name)}, 0, sizeof {_cname(name)});"] if zero else []
        if not self.top:                        # a lane function allocating per call: numba runs it
            self.fail(call, "an array of a run-time size in a lane function")
        self.heap[name] = elem
        size = self.expr(call.args[0])
        c = _cname(name)
        return [f"{ind}free({c}); {name}_len = {size};",
                f"{ind}{c} = rc_alloc({name}_len, sizeof *{c});",
                f"{ind}if (!{c}) {{ rc_err = 1; goto rc_end; }}"]

    def for_(self, s, d) -> list:
        ind = "    " * d
        it = s.iter
        if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                and isinstance(s.target, ast.Name) and not s.orelse):
            self.fail(s, "a loop other than `for name in range(...)`")
        a = [self.expr(x) for x in it.args]
        start, stop, step = ("0", a[0], "1") if len(a) == 1 else (a[0], a[1], "1") if len(a) == 2 else tuple(a)
        if len(a) == 3 and self._number(it.args[2]) is None:
            self.fail(s, "a range with a run-time step")
        v = _cname(s.target.id)
        cmp = ">" if len(a) == 3 and self._number(it.args[2]) < 0 else "<"
        nums = [self._number(x) for x in it.args]
        if self.in_simd and all(n is not None for n in nums) and len(range(*map(int, nums))) <= 64:
            # inside a lane loop a loop over rows is written out (gcc vectorises only innermost loops)
            out = []
            for k in range(*map(int, nums)):
                out += [f"{ind}{{", f"{ind}    {v} = {k};"] + self.block(s.body, d + 1) + [f"{ind}}}"]
            return out
        self.sums = []
        if self.top and self._simd(s):          # the generated loop's lane loops only, never a component's
            # names the body assigns are private to a lane: declared in the body (they are read nowhere else)
            sums = self.sums
            shadow = sorted({n.id for n in ast.walk(ast.Module(body=s.body, type_ignores=[]))
                             if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)} - set(sums))
            decl = [f"{ind}    {_ctype(self.types[n])} {_cname(n)};" for n in shadow if n != s.target.id]
            used = {n.id for n in ast.walk(s) if isinstance(n, ast.Name)}
            own = {n: rows for n, rows in self.private_buffers().items() if n in used}
            saved = {n: self.types[n] for n in own}
            for n, rows in own.items():         # the lane's rows in locals (registers), by row: see private_buffers
                self.types[n] = P(saved[n].elem, str(rows), private=True)
                decl.append(f"{ind}    {_PTR[saved[n].elem]} {_cname(n)}[{rows}];")
            self.in_simd = True
            try:
                body = self.block(s.body, d + 1)
            finally:
                self.in_simd = False
                self.types.update(saved)
            red = f" reduction(+:{', '.join(_cname(n) for n in sums)})" if sums else ""
            # gcc's omp simd makes a lane's local arrays arrays of lanes in memory and then vectorises no such
            # loop: one with private buffers says only that its lanes are independent
            pragma = "#pragma GCC ivdep" if own else f"#pragma omp simd{red}"
            return [f"{ind}{pragma}", f"{ind}for ({v} = 0; {v} < {W}; {v}++) {{"] + decl + body + [f"{ind}}}"]
        # Python's range: the bound evaluated once, a counter of its own (the body may assign the name), and
        # the name left at its last value (unchanged by an empty range)
        n, i = f"_rc_n{d}", f"_rc_i{d}"
        step_i = "++" if step == "1" else f" += {step}"
        return ([f"{ind}{{", f"{ind}    long long {n} = {stop}, {i};",
                 f"{ind}    for ({i} = {start}; {i} {cmp} {n}; {i}{step_i}) {{", f"{ind}        {v} = {i};"]
                + self.block(s.body, d + 2) + [f"{ind}    }}", f"{ind}}}"])

    def _simd(self, s) -> bool:
        """``for l in range(W)`` that gcc may run lane-parallel: no exits, no scalar accumulated across
        lanes, no calls with effects beyond the lane (the engine's helpers), and every name the body
        assigns read nowhere outside it except under a loop that rebinds it (so it can be private)."""
        if not (len(s.iter.args) == 1 and isinstance(s.iter.args[0], ast.Constant) and s.iter.args[0].value == W):
            return False
        stores, sums, reads = set(), set(), set()
        for n in ast.walk(ast.Module(body=s.body, type_ignores=[])):
            if isinstance(n, (ast.Break, ast.Continue, ast.Return)):
                return False
            if isinstance(n, ast.AugAssign) and isinstance(n.target, ast.Name):
                if not (isinstance(n.op, ast.Add) and self.types.get(n.target.id) == I):
                    return False
                sums.add(n.target.id)           # an integer count over the lanes: a reduction
            if isinstance(n, ast.Call) and self._callee(n) == "fp_flag_clear":
                return False
            if isinstance(n, ast.Subscript) and isinstance(n.value, ast.Attribute):
                return False                    # an output
            if isinstance(n, ast.Name):
                (stores if isinstance(n.ctx, ast.Store) else reads).add(n.id)
        stores.discard(s.target.id)
        if any(self._read_outside(n, s) for n in stores - sums):
            return False
        if sums & reads:                        # a count read inside the loop is not a reduction
            return False
        self.sums = sorted(sums)
        return True

    def private_buffers(self) -> dict:
        """run_blocks' block buffers (views of ``S``, name -> rows) that are private to each lane loop using
        them: every use lies in a lane loop (:meth:`_simd`, no reduction), which writes each row of the buffer
        (itself, or through a lane function's parameter that it only writes) before it reads it. Nothing
        then flows through the buffer from one lane loop, or one period, to another, and a lane's rows live
        in a local array of the loop body (registers, by row) in place of the block's rows in memory: the
        same operations on the same values, without the stores and loads. The RK stages, the stage state
        and the disturbance of a substep are such buffers; the state and the saved state are not."""
        if self.private is not None:
            return self.private
        self.private = {}
        if not (self.top and self.mod.private):
            return self.private
        views = {}
        for st in ast.walk(self.tree):
            if (isinstance(st, ast.Assign) and len(st.targets) == 1 and isinstance(st.targets[0], ast.Name)
                    and isinstance(st.value, ast.Subscript) and isinstance(st.value.value, ast.Name)
                    and st.value.value.id == "S" and isinstance(st.value.slice, ast.Slice)):
                sl = st.value.slice
                lo, hi = (self._number(x) if x is not None else None for x in (sl.lower, sl.upper))
                if lo is not None and hi is not None and hi > lo and (hi - lo) % W == 0 \
                        and self.types.get(st.targets[0].id) == P("f", str(int(hi - lo))):
                    views[st.targets[0].id] = (st, int(hi - lo) // W)
        assigns = {id(st) for st, _ in views.values()}
        by_loop: dict = {}                      # lane loop -> the buffers it uses
        bad = set()                             # buffers used outside a lane-parallel loop

        def walk(node, loop):
            if isinstance(node, ast.For) and isinstance(node.target, ast.Name) and node.target.id == "l":
                # a lane loop that is not lane-parallel (or counts over the lanes): nothing private in it
                loop = node if self._simd(node) and not self.sums else None
            if isinstance(node, ast.Name) and node.id in views:
                if loop is None:
                    bad.add(node.id)
                else:
                    by_loop.setdefault(loop, set()).add(node.id)
            if id(node) not in assigns:         # a view's own assignment is no use of it
                for c in ast.iter_child_nodes(node):
                    walk(c, loop)
        walk(self.tree, None)
        used = set().union(*by_loop.values())
        for lp, names in by_loop.items():         # one walk of each lane loop for all its buffers
            bad |= _Defs(self.mod, {n: views[n][1] for n in names}, "l").run(lp.body)
        self.private = {n: views[n][1] for n in views if n in used and n not in bad}
        return self.private

    def _read_outside(self, name, loop) -> bool:
        """Whether ``name`` is read outside ``loop`` other than under a ``for`` that rebinds it."""
        if self._loads is None:                 # every read of every name, with the nodes above it (once)
            self._loads = {}

            def walk(node, above):
                if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load):
                    self._loads.setdefault(node.id, []).append(above)
                for c in ast.iter_child_nodes(node):
                    walk(c, above + (node,))
            walk(self.tree, ())
        for above in self._loads.get(name, ()):
            if any(a is loop for a in above):
                continue
            if not any(isinstance(a, ast.For) and isinstance(a.target, ast.Name) and a.target.id == name
                       for a in above):
                return True
        return False


_MISSING = object()


def _int_value(e, env: dict):
    """The value of integer index arithmetic (literals, names bound in ``env``, ``+ - *``), else None."""
    if isinstance(e, ast.Constant) and type(e.value) is int:
        return e.value
    if isinstance(e, ast.Name):
        return env.get(e.id)
    if isinstance(e, ast.BinOp) and isinstance(e.op, (ast.Add, ast.Sub, ast.Mult)):
        a, b = _int_value(e.left, env), _int_value(e.right, env)
        if a is None or b is None:
            return None
        return a + b if isinstance(e.op, ast.Add) else a - b if isinstance(e.op, ast.Sub) else a * b
    return None


class _Defs:
    """Which rows of some flat lane buffers (``rows``: name -> rows, None where not known) a run of
    statements writes before it reads them, in program order. ``run`` gives the names some row of which
    was read before the run wrote it, or used otherwise (the others: every read after a write of its row in
    the same run, counting the writes a lane function makes through a parameter, :func:`_param_use`);
    ``wrote`` holds the rows certainly written."""

    def __init__(self, mod, rows: dict, lane: str):
        self.mod, self.n, self.lane = mod, rows, lane
        self.wrote = {k: set() for k in rows}
        self.bad: set = set()
        self.stopped = False
        self.cond = 0                           # inside a branch of an expression: its calls' writes uncertain

    def run(self, body) -> set:
        self.stmts(body, {})
        return self.bad

    def _row(self, idx, env):
        if isinstance(idx, ast.BinOp) and isinstance(idx.op, ast.Add) and isinstance(idx.right, ast.Name) \
                and idx.right.id == self.lane:
            v = _int_value(idx.left, env)
            if v is not None and v >= 0 and v % W == 0:
                return v // W
        return None

    def _mine(self, e) -> set:
        return {n.id for n in ast.walk(e) if isinstance(n, ast.Name) and n.id in self.n}

    def read(self, name, row):
        if row is None or row not in self.wrote[name]:
            self.bad.add(name)

    def expr(self, e, env):
        if isinstance(e, ast.Subscript) and isinstance(e.value, ast.Name) and e.value.id in self.n:
            self.expr(e.slice, env)
            self.read(e.value.id, self._row(e.slice, env))
        elif isinstance(e, ast.Call):
            self.call(e, env)
        elif isinstance(e, ast.Name) and e.id in self.n:
            self.read(e.id, None)               # any other use
        elif isinstance(e, (ast.IfExp, ast.BoolOp, ast.Compare)):
            first, rest = ((e.test, [e.body, e.orelse]) if isinstance(e, ast.IfExp) else
                           (e.values[0], e.values[1:]) if isinstance(e, ast.BoolOp) else
                           (e.left, e.comparators))             # a chain of comparisons stops at the first false
            self.expr(first, env)
            self.cond += 1                      # evaluated only sometimes: reads count, writes do not
            for c in rest:
                self.expr(c, env)
            self.cond -= 1
        else:
            for c in ast.iter_child_nodes(e):
                self.expr(c, env)

    def call(self, e, env):
        fn = e.func.id if isinstance(e.func, ast.Name) else None
        if fn not in self.mod.defs:
            for c in ast.iter_child_nodes(e):
                self.expr(c, env)
            return
        params = [a.arg for a in self.mod.defs[fn].args.args]
        given = []
        for k, a in enumerate(e.args):
            if isinstance(a, ast.Name) and a.id in self.n and k < len(params):
                given.append((a.id, params[k]))
            else:
                self.expr(a, env)
        names = [g for g, _ in given]
        self.bad |= {g for g in names if names.count(g) > 1}     # one buffer as two parameters
        for name, param in given:
            reads, wrote = _param_use(self.mod, fn, param)
            if reads:                           # the function may read any row: all of them written before
                if self.n[name] is None or not set(range(self.n[name])) <= self.wrote[name]:
                    self.bad.add(name)
            if not (self.stopped or self.cond):
                self.wrote[name] |= wrote

    def write(self, t, env):
        if isinstance(t, ast.Subscript) and isinstance(t.value, ast.Name) and t.value.id in self.n:
            self.expr(t.slice, env)
            row = self._row(t.slice, env)
            if row is not None and not self.stopped:
                self.wrote[t.value.id].add(row)
        elif isinstance(t, ast.Name) and t.id in self.n:
            self.bad.add(t.id)                  # the name rebound
        elif isinstance(t, ast.Tuple):
            for x in t.elts:
                self.write(x, env)
        else:
            self.expr(t, env)

    def stmts(self, body, env):
        for st in body:
            if isinstance(st, ast.Assign):
                self.expr(st.value, env)
                for t in st.targets:
                    self.write(t, env)
            elif isinstance(st, ast.AugAssign):
                self.expr(st.value, env)
                self.expr(st.target, env)       # a read of the target first
                self.write(st.target, env)
            elif isinstance(st, ast.Expr):
                self.expr(st.value, env)
            elif isinstance(st, ast.For) and isinstance(st.target, ast.Name) and isinstance(st.iter, ast.Call) \
                    and isinstance(st.iter.func, ast.Name) and st.iter.func.id == "range" and not st.orelse:
                bounds = [_int_value(a, env) for a in st.iter.args]
                rebound = any(isinstance(n, ast.Name) and n.id == st.target.id and isinstance(n.ctx, ast.Store)
                              for b in st.body for n in ast.walk(b))       # the body assigns the loop's name
                if all(b is not None for b in bounds) and len(range(*bounds)) <= 64 and not rebound:
                    for v in range(*bounds):
                        self.stmts(st.body, {**env, st.target.id: v})
                else:
                    self.bad |= self._mine(st)
                if any(isinstance(n, (ast.Break, ast.Return)) for n in ast.walk(st)):
                    self.stopped = True
            elif isinstance(st, ast.Return):
                if st.value is not None:
                    self.expr(st.value, env)
                self.stopped = True
            elif isinstance(st, (ast.Pass, ast.Break, ast.Continue)):
                self.stopped = self.stopped or not isinstance(st, ast.Pass)
            else:                               # if, while, ...: no use of the buffers inside
                self.bad |= self._mine(st)
                if any(isinstance(n, (ast.Break, ast.Continue, ast.Return)) for n in ast.walk(st)):
                    self.stopped = True


def _param_use(mod, fn: str, param: str) -> tuple:
    """(whether lane function ``fn`` may read its array parameter ``param`` at a row it has not written
    first, the rows it certainly writes): the rows are those of its flat lane index ``row * W + _rc_j``."""
    key = (fn, param)
    if key not in mod.uses:
        mod.uses[key] = (True, set())           # while this one is worked out (a cycle): reads, writes none
        d = _Defs(mod, {param: None}, "_rc_j")
        mod.uses[key] = (bool(d.run(mod.defs[fn].body)), d.wrote[param])
    return mod.uses[key]


#: the blocked template's helpers (robustctl.engine.blocked: _zeros64) in C and the structs the entry
#: receives, after :data:`.cloop.SHARED` (the settings, rc_any_positive ...); the noise generator,
#: ``blocked._lane_normals``, is translated (:func:`_translated`)
RUNTIME = r"""
typedef struct {
    const double *F_p; const long long *I_p; const double *F_c; const long long *I_c;
    const double *F_q; const long long *I_q; const double *F_a; const long long *I_a;
    long long rows_F_p, cols_F_p, rows_I_p, cols_I_p, rows_F_c, cols_F_c, rows_I_c, cols_I_c;
    long long rows_F_q, cols_F_q, rows_I_q, cols_I_q, rows_F_a, cols_F_a, rows_I_a, cols_I_a;
} rc_tables;

typedef struct {
    double *x, *u, *v, *r, *z;
    signed char *status;
    double *t_fail, *u_peak;
    long long nt, w_x, w_u, w_v, w_r, w_z;
} rc_out;

static __thread int rc_zerodiv;    /* a negative integer power of zero in this range (numba raises) */

static void *rc_alloc(long long n, size_t size) {
    size_t bytes = ((size_t)(n > 0 ? n : 1) * size + 63) / 64 * 64;
    void *p = aligned_alloc(64, bytes);
    if (p) memset(p, 0, bytes);
    return p;
}

static inline double rc_fmodpy(double a, double b) {
    double m = fmod(a, b);
    if (m != 0.0) { if ((b < 0.0) != (m < 0.0)) m += b; } else m = copysign(0.0, b);
    return m;
}
"""

#: this translator's own helpers (beside robustctl.codegen.c.HELPERS)
_HELPERS = {"wrap": "static inline long long rc_wrap(long long i, long long n) {{ return i < 0 ? i + n : i; }}"}

#: the entry ctypes calls: blocks b0 .. b1 - 1; 1 where a work vector could not be allocated, 2 where a
#: negative integer power of zero was taken (numba raises ZeroDivisionError there)
ENTRY = r"""
RC_EXPORT int rc_run_blocks(const rc_tables *tab, const double *X0, const uint64_t *seeds, const rc_cfg *cfg,
                            double *rtab, long long nr, rc_out *out, int check, unsigned char *flagged,
                            long long b0, long long b1, long long N) {
    int err;
    rc_zerodiv = 0;
    err = run_blocks_c(tab, X0, seeds, cfg, rtab, nr, out, check, flagged, b0, b1, N);
    return err ? err : (rc_zerodiv ? 2 : 0);
}
"""


def source(text: str, glob: dict, sizes: dict) -> str:
    """The C file of a generated blocked module (``text``: its lane functions and ``run_blocks``; ``glob``: the
    globals they were generated with)."""
    from .cloop import SHARED
    mod = _module_of(text, glob)
    helpers = [(HELPERS.get(h) or _HELPERS[h]).format(R="double", I="long long", pow="pow", fabs="fabs", sqrt="sqrt",
                                                       zerodiv_r="if (r == 0.0) rc_zerodiv = 1; ",  # run() raises it for the batch
                                                       zerodiv_i="")       # numba's numpy model: n // 0 is 0
               for h in mod.helpers if h in HELPERS or h in _HELPERS]      # the others are RUNTIME's
    defs = [f"#define RC_{n.upper()} {int(v)}" for n, v in sizes.items()]
    defs += ["#define RC_EXPORT __attribute__((visibility(\"default\")))"]
    head = ["/* Generated by robustctl from the blocked kernel's module (kernel.py): do not edit. */"]
    notes = [ln[1:].rstrip().replace("*/", "* /")
             for ln in itertools.takewhile(lambda ln: ln.startswith("#"), text.splitlines())]
    if notes:                   # the module's first paragraph: which parameter each table row holds (the field map)
        head += ["/*"] + [" *" + n for n in notes] + [" */"]
    head += ["#include <math.h>", "#include <stdint.h>", "#include <stdlib.h>", "#include <string.h>"]
    return "\n".join(head + defs + [_translated(), SHARED, RUNTIME] + helpers + mod.texts + [mod.loop, ENTRY])


@functools.cache
def _translated() -> str:
    """vmath's functions and the blocked template's noise generator (``blocked._lane_normals``, with the hash of
    :mod:`.rng` it calls) in C, translated from their Python by :mod:`robustctl.codegen.c`."""
    from ..codegen.c import ARRAY, INT, NONNEG_INT, U64
    from . import blocked, cvmath
    tr = cvmath.translator()
    tr.function(blocked._lane_normals, (U64, INT, ARRAY, NONNEG_INT, NONNEG_INT), name="rc_lane_normals")
    return cvmath.PRELUDE + "\n" + tr.source() + "\n"


# ---------------------------------------------------------------------- fused multiply-adds
def _module_of(text: str, glob: dict, private: bool | None = None) -> _Module:
    """The generated module with every function reachable from ``run_blocks`` translated (types known);
    ``private``: keep lane-private buffers in locals (default :data:`PRIVATE`)."""
    from .result import Status
    private = PRIVATE if private is None else private
    for private in (True, False)[0 if private else 1:]:   # private buffers in locals, else every buffer in the block
        mod = _Module(text, glob, Status)
        mod.private = private
        if "run_blocks" not in mod.defs:
            raise Untranslatable("no run_blocks")
        body = _Body(mod, mod.defs["run_blocks"], tuple(_ARGS[a.arg] for a in mod.defs["run_blocks"].args.args))
        body.types["rc_err"] = B
        try:
            mod.loop = body.render("run_blocks_c")[0]
            mod.private_rows = body.private_buffers()
        except _NotPrivate:
            if not private:
                raise
            continue
        return mod


def fuse(text: str, glob: dict) -> str:
    """``text`` with every real ``a * b + c`` (``c + a * b``, ``a * b - c``, ``c - a * b``, ``x += a * b``)
    written as one fused multiply-add, ``_fma(a, b, c)``: one rounding where the processor has them, and the
    same bits in the numba and the C build (where it is left to the compiler, LLVM and gcc fuse different
    pairs, and only on processors with FMA). A product on the left is fused before one on the right; an
    operation fuses only where all three operands are reals under every signature the function is called
    with. Comments and layout are kept (the rewrite replaces expressions in place)."""
    mod = _module_of(text, glob, private=False)    # the operand types: the same with or without private buffers
    seen = mod.seen

    def real(node):
        got = seen.get(id(node))
        return bool(got) and all(all(t == F for t in pair) for pair in got)

    def product(e):
        return isinstance(e, ast.BinOp) and isinstance(e.op, ast.Mult) and real(e)

    lines = text.split("\n")
    starts = [0]
    for ln in lines:
        starts.append(starts[-1] + len(ln) + 1)

    def off(line, col):                          # ast's columns count UTF-8 bytes
        return starts[line - 1] + len(lines[line - 1].encode()[:col].decode(errors="ignore"))

    def seg(node):
        return off(node.lineno, node.col_offset), off(node.end_lineno, node.end_col_offset)

    def render(node) -> str:
        """The new source of ``node``: its own text with the fused children rewritten."""
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)) and real(node):
            left, right = node.left, node.right
            if product(left):
                c = render(right)
                return (f"_fma({render(left.left)}, {render(left.right)}, "
                        f"{c if isinstance(node.op, ast.Add) else '-(' + c + ')'})")
            if product(right):
                a = render(right.left)
                return (f"_fma({a if isinstance(node.op, ast.Add) else '-(' + a + ')'}, {render(right.right)}, "
                        f"{render(left)})")
        if isinstance(node, ast.AugAssign) and isinstance(node.op, ast.Add) and product(node.value) and real(node):
            t = render(node.target)
            return f"{t} = _fma({render(node.value.left)}, {render(node.value.right)}, {t})"
        a, b = seg(node)
        out, pos = [], a
        children = [c for c in ast.iter_child_nodes(node)
                    if hasattr(c, "lineno") and not isinstance(c, (ast.expr_context, ast.arguments))]
        for child in sorted(children, key=seg):          # source order (a ternary's body precedes its test)
            ca, cb = seg(child)
            if ca < pos:                        # decorators and the like that precede: keep as they are
                continue
            out.append(text[pos:ca])
            out.append(render(child))
            pos = cb
        out.append(text[pos:b])
        return "".join(out)

    pieces, pos = [], 0
    for node in mod.tree.body:
        if isinstance(node, ast.FunctionDef):
            a, b = seg(node)
            pieces += [text[pos:a], render(node)]
            pos = b
    pieces.append(text[pos:])
    return "".join(pieces)


# ---------------------------------------------------------------------- build and run
#: gcc's flags: every operation as written (no contraction, no fast-math: the numba build's bits), the
#: lane loops vectorised for this processor (``-march=native``: the cache key holds the processor's name
#: and features, so a cache shared between machines never loads another processor's build)
CFLAGS = ("-std=gnu11", "-O3", "-march=native", "-fopenmp-simd", "-ffp-contract=off", "-fno-math-errno",
          "-fPIC", "-shared")


def _host() -> str:
    import llvmlite.binding as llvm
    return f"{llvm.get_host_cpu_name()} {llvm.get_host_cpu_features().flatten()}"


class CBlocked:
    """A loaded C build of one blocked kernel: ``rc_run_blocks`` (ctypes), its cache folder and key."""

    def __init__(self, lib, folder, key):
        import ctypes
        self.lib, self.folder, self.key = lib, folder, key
        vp, ll = ctypes.c_void_p, ctypes.c_longlong
        lib.rc_run_blocks.argtypes = [vp, vp, vp, vp, vp, ll, vp, ctypes.c_int, vp, ll, ll, ll]
        lib.rc_run_blocks.restype = ctypes.c_int


_BUILT: dict = {}


def build(text: str, glob: dict, sizes: dict, label: str) -> CBlocked:
    """The loaded C build of the generated blocked module ``text`` (translated, compiled or taken from the
    cache); raises :class:`.cloop.CUnavailable` where it cannot be made (the numba build runs)."""
    from .cloop import load, remembered

    def make():
        c = f"/* host: {_host()} */\n" + source(text, glob, sizes)
        return load(c, label, cflags=CFLAGS, template="cblocked", wrap=CBlocked)
    # the generated text names a module global by an alias (``_rc_g0_GAIN``) whose value is in ``glob``: the same
    # text with another value (a notebook cell run again with GAIN changed) is another build
    key = (text, tuple(sorted(sizes.items())), PRIVATE, tuple((n, _frozen(v)) for n, v in sorted(glob.items())))
    return remembered(_BUILT, key, make, Untranslatable, "the generated blocked module cannot be translated to C")


def _frozen(v):
    """A hashable stand-in for the value of a generated module's global: numbers and strings themselves, arrays
    and tuples by their contents, anything else (functions, modules, classes) by identity."""
    if isinstance(v, (bool, int, float, complex, str, bytes, type(None), np.generic)):
        return type(v).__name__, v
    if isinstance(v, np.ndarray):
        return "ndarray", v.dtype.str, v.shape, v.tobytes()
    if isinstance(v, (tuple, list)):
        return type(v).__name__, tuple(_frozen(x) for x in v)
    return "id", id(v)


@functools.cache
def _structs():
    """The ctypes twins of RUNTIME's ``rc_tables`` and ``rc_out``."""
    import ctypes

    class Tables(ctypes.Structure):
        _fields_ = [(f"p{i}", ctypes.c_void_p) for i in range(8)] + [(f"d{i}", ctypes.c_longlong) for i in range(16)]

    class Out(ctypes.Structure):
        _fields_ = [(n, ctypes.c_void_p) for n in ("x", "u", "v", "r", "z", "status", "t_fail", "u_peak")] + \
                   [(n, ctypes.c_longlong) for n in ("nt", "w_x", "w_u", "w_v", "w_r", "w_z")]
    return Tables, Out


def run(cb: CBlocked, ptab, X0, seeds, cfg, rtab, outs, check: bool, flagged, on_threads, nblocks: int,
        per_task: int, blocks=None) -> None:
    """Blocks ``0 .. nblocks - 1`` (or the block numbers ``blocks``) on the C build, on threads as the numba
    build's ranges (``on_threads(call, n, per_task)``)."""
    import ctypes

    from .cloop import cfg_struct

    def ptr(a):
        return a.ctypes.data

    tabs = [np.ascontiguousarray(t) for t in ptab]
    dims = []
    for t in tabs:
        dims += [t.shape[0], t.shape[1]]
    Tables, Out = _structs()
    for a in (X0, seeds, rtab, outs.x, outs.u, outs.v, outs.r, outs.z, outs.status, outs.t_fail, outs.u_peak, flagged):
        assert a.flags.c_contiguous
    assert outs.status.dtype == np.int8 and seeds.dtype == np.uint64 and flagged.dtype == np.bool_
    tb = Tables(*[ptr(t) for t in tabs], *dims)
    ob = Out(*[ptr(getattr(outs, n)) for n in ("x", "u", "v", "r", "z", "status", "t_fail", "u_peak")],
             outs.x.shape[1], *[getattr(outs, n).shape[2] for n in ("x", "u", "v", "r", "z")])
    c, keep = cfg_struct(cfg, outs.x.shape[1])
    args = (ctypes.byref(tb), ptr(X0), ptr(seeds), ctypes.byref(c), ptr(rtab), rtab.shape[1], ctypes.byref(ob),
            int(bool(check)), ptr(flagged))
    N = X0.shape[0]

    def call(a, b):
        for lo, hi in ([(a, b)] if blocks is None else [(int(blocks[j]), int(blocks[j]) + 1) for j in range(a, b)]):
            err = cb.lib.rc_run_blocks(*args, lo, hi, N)
            if err == 2:
                raise ZeroDivisionError("division by zero")           # where numba's build raises it
            if err:
                raise MemoryError(f"the blocked kernel's C build could not allocate its work vectors (blocks {lo} .. "
                                  f"{hi - 1})")

    on_threads(call, nblocks if blocks is None else len(blocks), per_task)
    del keep, tabs
