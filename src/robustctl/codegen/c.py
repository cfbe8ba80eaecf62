"""C99 code generation for a controller's ``init`` and ``step``, from the same Python source numba compiles.

The numba functions of a controller (and every helper they call) are parsed with :mod:`ast` and
translated statement by statement: scalars become ``double`` (or ``float``) and ``int`` by a
small type inference, arrays are pointers with a length (``a.shape[0]`` becomes ``a_len``),
slices ``c[a:b]`` become ``c + a``, ``np.empty(n)`` a local array, ``x.reshape((n, m))`` a
strided view, ``math.*`` the C library. The controller's packed parameters become a
``static const`` array, its state a struct; there is no dynamic memory and nothing beyond
``math.h``. What the translator does not know (a construct outside that subset) is an error
naming the function and line, never silently wrong code.
"""
from __future__ import annotations

import ast
import functools
import inspect
import math
import textwrap
from dataclasses import dataclass, field

import numpy as np

from ..errors import RobustCtlError

INT, REAL, ARRAY = "int", "real", "array"
MATH1 = {"sin", "cos", "tan", "tanh", "cosh", "sinh", "exp", "log", "sqrt", "atan", "asin", "acos", "floor", "ceil"}


class CodegenError(RobustCtlError):
    """A construct outside the translatable subset."""


def _py(fn):
    return getattr(fn, "py_func", fn)


@functools.lru_cache(maxsize=None)
def _returns_value(py) -> bool:
    """Whether the Python function ``py`` returns a value (parsed once per function)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(py))).body[0]
    return any(isinstance(n, ast.Return) and n.value is not None for n in ast.walk(tree))


@dataclass
class _Func:
    name: str          # C name
    sig: tuple         # kinds of the parameters
    text: str = ""
    ret: str = "void"


@dataclass
class Translator:
    precision: str = "float64"
    funcs: dict = field(default_factory=dict)       # (py function, sig) -> _Func
    order: list = field(default_factory=list)

    @property
    def real(self) -> str:
        return "double" if self.precision == "float64" else "float"

    def ctype(self, kind):
        return {INT: "int", REAL: self.real}[kind]

    def mathf(self, name):
        return name if self.precision == "float64" else name + "f"

    def const(self, v):
        if isinstance(v, bool):
            return "1" if v else "0"
        if isinstance(v, int):
            return str(v)
        s = repr(float(v))
        if s in ("inf", "-inf", "nan"):
            s = {"inf": "INFINITY", "-inf": "(-INFINITY)", "nan": "NAN"}[s]
            return s
        if "e" not in s and "." not in s:
            s += ".0"
        return s if self.precision == "float64" else s + "f"

    # ------------------------------------------------------------------ functions
    def function(self, fn, sig: tuple, top: bool = False) -> _Func:
        """Translate ``fn`` for parameter kinds ``sig`` (INT / REAL / ARRAY per parameter)."""
        py = _py(fn)
        key = (py, sig)
        if key in self.funcs:
            return self.funcs[key]
        name = f"rc_{py.__module__.split('.')[-1]}_{py.__name__}" + ("" if top else f"_{len(self.funcs)}")
        f = _Func(name, sig)
        self.funcs[key] = f
        src = textwrap.dedent(inspect.getsource(py))
        tree = ast.parse(src).body[0]
        body = _FuncBody(self, py, tree, sig)
        f.text, f.ret = body.render(name)
        self.order.append(key)
        return f

    def source(self) -> str:
        return "\n\n".join(self.funcs[k].text for k in self.order)


class _FuncBody:
    def __init__(self, tr: Translator, py, tree: ast.FunctionDef, sig):
        self.tr, self.py, self.tree = tr, py, tree
        self.globals = py.__globals__
        self.params = [a.arg for a in tree.args.args]
        if len(self.params) != len(sig):
            raise CodegenError(f"{py.__name__}: {len(self.params)} parameters, called with {len(sig)}")
        self.kinds = dict(zip(self.params, sig))
        self.strides = {}            # name -> column count of a reshaped 2-D view
        self.arrays = {}             # local array name -> length expression (C)
        self.ret = None
        self._infer()

    def fail(self, node, what):
        raise CodegenError(f"{self.py.__module__}.{self.py.__name__}, line {getattr(node, 'lineno', '?')}: "
                           f"cannot translate {what}")

    # ------------------------------------------------------------------ types
    def _infer(self):
        changed = True
        for _ in range(6):
            if not changed:
                break
            changed = False
            for node in ast.walk(self.tree):
                if isinstance(node, ast.For) and isinstance(node.target, ast.Name):
                    changed |= self._set(node.target.id, INT)
                elif isinstance(node, ast.Assign):
                    for tgt in node.targets:
                        pairs = zip(tgt.elts, node.value.elts) if isinstance(tgt, ast.Tuple) else [(tgt, node.value)]
                        for t, v in pairs:
                            if isinstance(t, ast.Name):
                                changed |= self._set(t.id, self.kind(v, soft=True))
                elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):
                    changed |= self._set(node.target.id, self.kind(node.value, soft=True))

    def _set(self, name, kind):
        if kind is None or name in self.params and self.kinds[name] == ARRAY:
            return False
        old = self.kinds.get(name)
        new = REAL if REAL in (old, kind) else (ARRAY if ARRAY in (old, kind) else kind)
        if old != new:
            self.kinds[name] = new
            return True
        return False

    def kind(self, e, soft=False):
        if isinstance(e, ast.Constant):
            return INT if isinstance(e.value, (bool, int)) else REAL
        if isinstance(e, ast.Name):
            if e.id in self.kinds:
                return self.kinds[e.id]
            g = self.globals.get(e.id)
            if isinstance(g, (int, float)) and not isinstance(g, bool):
                return INT if isinstance(g, int) else REAL
            return None if soft else self.fail(e, f"name {e.id!r}")
        if isinstance(e, ast.Attribute):
            if isinstance(e.value, ast.Name) and e.value.id == "math":
                return REAL
            return None if soft else self.fail(e, "attribute")
        if isinstance(e, ast.BinOp):
            a, b = self.kind(e.left, soft), self.kind(e.right, soft)
            if isinstance(e.op, ast.Div):
                return REAL
            if a is None or b is None:
                return None
            return INT if (a, b) == (INT, INT) else REAL
        if isinstance(e, ast.UnaryOp):
            return INT if isinstance(e.op, ast.Not) else self.kind(e.operand, soft)
        if isinstance(e, (ast.Compare, ast.BoolOp)):
            return INT
        if isinstance(e, ast.IfExp):
            a, b = self.kind(e.body, soft), self.kind(e.orelse, soft)
            return None if a is None or b is None else (INT if (a, b) == (INT, INT) else REAL)
        if isinstance(e, ast.Subscript):
            if isinstance(e.value, ast.Attribute) and e.value.attr == "shape":
                return INT
            return ARRAY if isinstance(e.slice, ast.Slice) else REAL
        if isinstance(e, ast.Call):
            fn = self.callee(e)
            if fn in ("int",):
                return INT
            if fn == "float" or fn in MATH1:
                return REAL
            if fn in ("abs", "min", "max"):
                ks = [self.kind(a, soft) for a in e.args]
                return None if None in ks else (INT if all(k == INT for k in ks) else REAL)
            if fn in ("np.empty", "np.zeros", "reshape"):
                return ARRAY
            if callable(fn):
                return REAL if _returns_value(_py(fn)) else None
            return None if soft else self.fail(e, "call")
        return None if soft else self.fail(e, type(e).__name__)

    def callee(self, call):
        f = call.func
        if isinstance(f, ast.Name):
            if f.id in ("int", "float", "abs", "min", "max", "range"):
                return f.id
            g = self.globals.get(f.id)
            if g is None:
                self.fail(call, f"call of unknown {f.id!r}")
            return g
        if isinstance(f, ast.Attribute):
            if isinstance(f.value, ast.Name) and f.value.id == "math" and f.attr in MATH1:
                return f.attr
            if isinstance(f.value, ast.Name) and f.value.id == "np" and f.attr in ("empty", "zeros"):
                return f"np.{f.attr}"
            if f.attr == "reshape":
                return "reshape"
        self.fail(call, "call")

    # ------------------------------------------------------------------ expressions
    def expr(self, e) -> str:
        tr = self.tr
        if isinstance(e, ast.Constant):
            return tr.const(e.value)
        if isinstance(e, ast.Name):
            if e.id in self.kinds:
                return e.id
            g = self.globals.get(e.id)
            if isinstance(g, (int, float)):
                return tr.const(g)
            self.fail(e, f"name {e.id!r}")
        if isinstance(e, ast.Attribute):
            if isinstance(e.value, ast.Name) and e.value.id == "math":
                if e.attr == "pi":
                    return tr.const(math.pi)
                if e.attr == "inf":
                    return "INFINITY"
            self.fail(e, f"attribute {e.attr}")
        if isinstance(e, ast.BinOp):
            a, b = self.expr(e.left), self.expr(e.right)
            ka, kb = self.kind(e.left), self.kind(e.right)
            if isinstance(e.op, ast.Pow):
                if isinstance(e.right, ast.Constant) and e.right.value == 2:
                    return f"(({a}) * ({a}))"
                return f"{tr.mathf('pow')}({a}, {b})"
            if isinstance(e.op, ast.Div):
                if (ka, kb) == (INT, INT):
                    a = f"({tr.real})({a})"
                return f"({a} / {b})"
            if isinstance(e.op, ast.FloorDiv):
                if (ka, kb) != (INT, INT):
                    self.fail(e, "// on reals")
                return f"({a} / {b})"
            if isinstance(e.op, ast.Mod):
                if (ka, kb) != (INT, INT):
                    self.fail(e, "% on reals")
                return f"({a} % {b})"
            op = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}.get(type(e.op))
            if op is None:
                self.fail(e, type(e.op).__name__)
            return f"({a} {op} {b})"
        if isinstance(e, ast.UnaryOp):
            v = self.expr(e.operand)
            if isinstance(e.op, ast.USub):
                return f"(-{v})"
            if isinstance(e.op, ast.Not):
                return f"(!{v})"
            if isinstance(e.op, ast.UAdd):
                return v
            self.fail(e, "unary op")
        if isinstance(e, ast.Compare):
            ops = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}
            parts, left = [], e.left
            for op, right in zip(e.ops, e.comparators):
                if type(op) not in ops:
                    self.fail(e, "comparison")
                parts.append(f"({self.expr(left)} {ops[type(op)]} {self.expr(right)})")
                left = right
            return "(" + " && ".join(parts) + ")"
        if isinstance(e, ast.BoolOp):
            j = " && " if isinstance(e.op, ast.And) else " || "
            return "(" + j.join(self.expr(v) for v in e.values) + ")"
        if isinstance(e, ast.IfExp):
            return f"({self.expr(e.test)} ? {self.expr(e.body)} : {self.expr(e.orelse)})"
        if isinstance(e, ast.Subscript):
            return self.subscript(e)
        if isinstance(e, ast.Call):
            return self.call(e)
        self.fail(e, type(e).__name__)

    def array_ref(self, e):
        """(pointer expression, length expression) for an array-valued expression."""
        if isinstance(e, ast.Name) and self.kinds.get(e.id) == ARRAY:
            return e.id, self.length(e.id)
        if isinstance(e, ast.Subscript) and isinstance(e.slice, ast.Slice):
            base, blen = self.array_ref(e.value)
            if e.slice.step is not None:
                self.fail(e, "a slice with a step")
            lo = self.expr(e.slice.lower) if e.slice.lower is not None else "0"
            hi = self.expr(e.slice.upper) if e.slice.upper is not None else blen
            return f"({base} + {lo})", f"(({hi}) - ({lo}))"
        self.fail(e, "array expression")

    def length(self, name):
        if name in self.arrays:
            return self.arrays[name]
        return f"{name}_len"

    def subscript(self, e):
        v = e.value
        if isinstance(v, ast.Attribute) and v.attr == "shape":
            if not (isinstance(v.value, ast.Name) and isinstance(e.slice, ast.Constant) and e.slice.value == 0):
                self.fail(e, "shape other than a.shape[0]")
            return self.length(v.value.id)
        if isinstance(e.slice, ast.Slice):
            self.fail(e, "a slice outside a call argument")
        base, _ = self.array_ref(v)
        if isinstance(e.slice, ast.Tuple):
            if not (isinstance(v, ast.Name) and v.id in self.strides) or len(e.slice.elts) != 2:
                self.fail(e, "multi-dimensional index")
            i, j = (self.expr(x) for x in e.slice.elts)
            return f"{base}[({i}) * ({self.strides[v.id]}) + ({j})]"
        return f"{base}[{self.expr(e.slice)}]"

    def call(self, e):
        fn = self.callee(e)
        tr = self.tr
        args = e.args
        if fn == "int":
            return f"((int)({self.expr(args[0])}))"
        if fn == "float":
            return f"(({tr.real})({self.expr(args[0])}))"
        if fn == "abs":
            return (f"abs({self.expr(args[0])})" if self.kind(args[0]) == INT
                    else f"{tr.mathf('fabs')}({self.expr(args[0])})")
        if fn in ("min", "max"):
            if len(args) != 2:
                self.fail(e, f"{fn} of {len(args)} arguments")
            a, b = (self.expr(x) for x in args)
            if all(self.kind(x) == INT for x in args):
                return f"(({a}) {'<' if fn == 'min' else '>'} ({b}) ? ({a}) : ({b}))"
            return f"{tr.mathf('fmin' if fn == 'min' else 'fmax')}({a}, {b})"
        if isinstance(fn, str) and fn in MATH1:
            return f"{tr.mathf(fn)}({self.expr(args[0])})"
        if callable(fn):
            sig, cargs = [], []
            for a in args:
                k = self.kind(a)
                if k == ARRAY:
                    p, n = self.array_ref(a)
                    cargs += [p, n]
                else:
                    cargs.append(self.expr(a))
                sig.append(k)
            f = tr.function(fn, tuple(sig))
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
            params += [f"{tr.real} *{p}", f"int {p}_len"] if k == ARRAY else [f"{tr.ctype(k)} {p}"]
        locs = [n for n, k in self.kinds.items() if n not in self.params and k in (INT, REAL)]
        decl = [f"    {tr.ctype(self.kinds[n])} {n};" for n in locs]
        used = [f"(void){p};" for p in self.params] + [f"(void){p}_len;" for p in self.params
                                                         if self.kinds[p] == ARRAY]
        decl.append("    " + " ".join(used))
        ret = "void" if self.ret is None else tr.ctype(self.ret)
        head = f"static {ret} {cname}({', '.join(params)})"
        return head + " {\n" + "\n".join(decl + lines) + "\n}", ret

    def stmt(self, s, d):
        ind = "    " * d
        if isinstance(s, ast.Expr):
            if isinstance(s.value, ast.Constant):      # docstring
                return []
            return [ind + self.expr(s.value) + ";"]
        if isinstance(s, ast.Pass):
            return []
        if isinstance(s, ast.Return):
            if s.value is None:
                return [ind + "return;"]
            k = self.kind(s.value)
            self.ret = REAL if REAL in (self.ret, k) else k
            return [ind + f"return {self.expr(s.value)};"]
        if isinstance(s, ast.Assign):
            out = []
            for tgt in s.targets:
                pairs = zip(tgt.elts, s.value.elts) if isinstance(tgt, ast.Tuple) else [(tgt, s.value)]
                for t, v in pairs:
                    out += self.assign(t, v, ind)
            return out
        if isinstance(s, ast.AugAssign):
            op = {ast.Add: "+=", ast.Sub: "-=", ast.Mult: "*=", ast.Div: "/="}.get(type(s.op))
            if op is None:
                self.fail(s, "augmented assignment")
            tgt = s.target.id if isinstance(s.target, ast.Name) else self.subscript(s.target)
            return [ind + f"{tgt} {op} {self.expr(s.value)};"]
        if isinstance(s, ast.For):
            it = s.iter
            if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                    and isinstance(s.target, ast.Name)) or s.orelse:
                self.fail(s, "a loop other than for i in range(...)")
            a = [self.expr(x) for x in it.args]
            lo, hi, st = ("0", a[0], "1") if len(a) == 1 else (a[0], a[1], a[2] if len(a) == 3 else "1")
            v = s.target.id
            body = [x for b in s.body for x in self.stmt(b, d + 1)]
            return [ind + f"for ({v} = {lo}; {v} < {hi}; {v} += {st}) {{"] + body + [ind + "}"]
        if isinstance(s, ast.If):
            out = [ind + f"if ({self.expr(s.test)}) {{"] + [x for b in s.body for x in self.stmt(b, d + 1)]
            if s.orelse:
                out += [ind + "} else {"] + [x for b in s.orelse for x in self.stmt(b, d + 1)]
            return out + [ind + "}"]
        self.fail(s, type(s).__name__)

    def assign(self, t, v, ind):
        if isinstance(t, ast.Name):
            if isinstance(v, ast.Call) and self.callee(v) in ("np.empty", "np.zeros"):
                n = self.expr(v.args[0])
                self.arrays[t.id] = n
                self.kinds[t.id] = ARRAY
                fill = [ind + f"for (int _i = 0; _i < {n}; _i++) {t.id}[_i] = 0;"] if self.callee(v) == "np.zeros" else []
                return [ind + f"{self.tr.real} {t.id}[{n}];"] + fill
            if isinstance(v, ast.Call) and self.callee(v) == "reshape":
                base, blen = self.array_ref(v.func.value)
                shape = v.args[0].elts if isinstance(v.args[0], ast.Tuple) else v.args
                self.strides[t.id] = self.expr(shape[1])
                self.arrays[t.id] = blen
                self.kinds[t.id] = ARRAY
                return [ind + f"{self.tr.real} *{t.id} = {base};"]
            if isinstance(v, ast.Subscript) and isinstance(v.slice, ast.Slice) and t.id not in self.arrays:
                base, blen = self.array_ref(v)          # a named view into another array
                self.arrays[t.id] = f"{t.id}_len"
                self.kinds[t.id] = ARRAY
                return [ind + f"{self.tr.real} *{t.id} = {base}; int {t.id}_len = {blen}; (void){t.id}_len;"]
            if self.kinds.get(t.id) == ARRAY:
                self.fail(t, f"rebinding array {t.id!r}")
            return [ind + f"{t.id} = {self.expr(v)};"]
        if isinstance(t, ast.Subscript):
            return [ind + f"{self.subscript(t)} = {self.expr(v)};"]
        self.fail(t, "assignment target")


# ---------------------------------------------------------------------- controller files
def generate(controller, *, Ts: float, nr: int, ny: int, precision: str = "float64", name: str | None = None):
    """(header, source) of a self-contained C99 translation of ``controller`` at period ``Ts``.

    ``ny``, ``nr``: lengths of the measurement and reference vectors the law reads.
    """
    from .._validate import choice, positive
    choice("precision", precision, ("float64", "float32"))
    positive("Ts", Ts)
    tr = Translator(precision)
    cls = type(controller)
    p = np.asarray(controller.pack(), dtype=float)
    nu, nz = controller.nu, controller.nz
    sig_init = (REAL, ARRAY, ARRAY, ARRAY, ARRAY)
    sig_step = (REAL, REAL, ARRAY, ARRAY, ARRAY, ARRAY, ARRAY, ARRAY)
    fi = tr.function(cls.init, sig_init, top=True)
    fs = tr.function(cls.step, sig_step, top=True)
    base = name or cls.__name__.lower()
    P, R = base.upper(), tr.real
    vals = ", ".join(tr.const(float(v)) for v in p)
    header = f"""/* Generated by robustctl {_version()} from {cls.__module__}.{cls.__name__}: do not edit.
 * C99, no dynamic memory, needs only math.h. Precision: {precision}.
 * Call {base}_init once with the first measurement, then {base}_step every {Ts!r} s. */
#ifndef {P}_H
#define {P}_H
#define {P}_NU {nu}
#define {P}_NZ {max(nz, 1)}
#define {P}_NY {ny}
#define {P}_NR {max(nr, 1)}
#define {P}_TS {tr.const(Ts)}
typedef struct {{ {R} z[{P}_NZ]; }} {base}_state;
void {base}_init({base}_state *s, {R} t, const {R} *y, const {R} *r);
void {base}_step({base}_state *s, {R} t, const {R} *y, const {R} *r, {R} *u);
#endif
"""
    src = f"""/* Generated by robustctl {_version()} from {cls.__module__}.{cls.__name__}: do not edit. */
#include <math.h>
#include "{base}.h"

/* packed parameters (gains and nominal model), as in {cls.__name__}.pack() */
static const {R} {P}_P[{max(p.size, 1)}] = {{{vals}}};

{tr.source()}

void {base}_init({base}_state *s, {R} t, const {R} *y, const {R} *r) {{
    {fi.name}(t, ({R} *)y, {P}_NY, ({R} *)r, {nr}, ({R} *){P}_P, {p.size}, s->z, {nz});
}}

void {base}_step({base}_state *s, {R} t, const {R} *y, const {R} *r, {R} *u) {{
    {R} znew[{P}_NZ];
    int i;
    for (i = 0; i < {P}_NZ; i++) znew[i] = s->z[i];
    {fs.name}(t, {P}_TS, ({R} *)y, {P}_NY, ({R} *)r, {nr}, ({R} *){P}_P, {p.size}, s->z, {nz}, u, {P}_NU, znew, {nz});
    for (i = 0; i < {P}_NZ; i++) s->z[i] = znew[i];
}}
"""
    return header, src


def _version():
    from .. import __version__
    return __version__
