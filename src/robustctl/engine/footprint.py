"""Which entries of its vector arguments a component function reads and writes, from its code.

The engine, the step API and the C generator give every slot function vectors of known lengths
(``y`` of ``ny`` values, ``dx`` of ``nx``, ...: :data:`ARGS`). Before anything is compiled or run,
:func:`check` walks the Python source of the slot function and of every function it calls
(numba dispatchers included) and finds every index of a slot vector: a constant (``r[1]``), a
loop index (``for j in range(4): y[j]``, ``range(p.n)``, ``range(x.shape[0])``), or arithmetic on
such values, each evaluated as an interval with the sizes and the parameter values of the run
(the largest over a batch). An ``if`` whose test these values decide (``if r.shape[0] > 1``)
keeps only the branch that runs; a loop index is narrowed by a test on it (``if j < ny``).

* An index that is past the end of its vector on a path that always runs is refused, with one
  :class:`SizeError` that names the function, its line and file, the index, both sizes and the fix.
* An index the walk cannot bound (read from data, a ``while`` loop, an index past the end on a
  path that may not run) is returned as *unproven*: the caller checks those at run time (the step
  API with guard entries after its buffers; see ``docs/components.md``).

The walk is an interpretation over intervals: no code runs, nothing is compiled.
"""
from __future__ import annotations

import ast
import builtins
import enum
import functools
import math
import types
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ParameterError
from .contract import SIZES, TEMPLATE_OF
from .linker import names_of, python_function, source_of

#: per slot of the kernels (:mod:`.loop`, :mod:`.calls`): its arguments in order, each with the size
#: that the engine, the step API and the C code give it (``None``: a scalar; ``"rec"``: the record), from
#: the one slot table :data:`robustctl.engine.contract.SLOTS`
ARGS = SIZES


class SizeError(ParameterError):
    """A component function indexes a vector past the size the run gives it."""


# ---------------------------------------------------------------------- abstract values
INF = math.inf
#: a loop of at most this many iterations is walked value by value (its indices constants in each)
ENUMERATE = 64


@dataclass(frozen=True)
class Iv:
    """A number in [lo, hi] (lo > hi: no value, an empty range). ``exact``: both ends are values it takes (a
    constant, a loop index, arithmetic on them), not only bounds (a join of assignments, an entry of a table)."""

    lo: float
    hi: float
    exact: bool = field(default=True, compare=False)

    @property
    def const(self):
        return self.lo if self.lo == self.hi else None

    def join(self, o):
        return Iv(min(self.lo, o.lo), max(self.hi, o.hi), self == o and self.exact and o.exact)

    def bound(self):
        """The same range, as a bound only."""
        return Iv(self.lo, self.hi, False)


ANY = Iv(-INF, INF, False)
BOOL = Iv(0, 1)


@dataclass(frozen=True)
class Vec:
    """A slot vector (or a view ``v[off:]`` of one): argument ``arg`` of ``size`` entries, named ``size_name``."""

    arg: str
    size_name: str
    size: int
    off: int | None = 0           # None: a view whose start is not known
    n: int | None = None          # the view's length (None: not known)


@dataclass(frozen=True)
class Rec:
    """A parameter record (``path``: a nested record) over the rows of a run."""

    rows: object                  # the structured array (one row per sample)
    path: tuple = ()

    def attr(self, name):
        a = self.rows
        for p in self.path:
            a = a[p]
        if a.dtype.names is None or name not in a.dtype.names:
            return None
        sub = a[name]
        if sub.dtype.names is not None:
            return Rec(self.rows, self.path + (name,))
        if sub.ndim > 1:
            v = _range_of(sub)
            return Field(tuple(int(n) for n in sub.shape[1:]), None if v is None else v.bound())
        return _range_of(sub)


@dataclass(frozen=True)
class Field:
    """A vector or matrix field of a record: its shape and the range of its entries."""

    shape: tuple
    values: object


@dataclass(frozen=True)
class Shape:
    dims: tuple


@dataclass(frozen=True)
class Obj:
    """A global object the walk knows by identity (a module, a function, an enumeration)."""

    obj: object


def _range_of(a) -> Iv | None:
    a = np.asarray(a)
    if a.size == 0 or a.dtype.kind not in "biuf":
        return None
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        return ANY
    lo, hi = a.min(), a.max()
    if a.dtype.kind in "biu":
        return Iv(int(lo), int(hi))
    return Iv(float(lo), float(hi))


def _num(v):
    return Iv(v, v) if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) \
        else (Iv(int(v), int(v)) if isinstance(v, (bool, np.bool_)) else None)


def _join(a, b):
    if isinstance(a, Iv) and isinstance(b, Iv):
        return a.join(b)
    return a if a == b else None


def _mul(a: Iv, b: Iv) -> Iv:
    ps = [x * y for x in (a.lo, a.hi) for y in (b.lo, b.hi) if not (math.isinf(x) and y == 0 or math.isinf(y) and x == 0)]
    return Iv(min(ps), max(ps), a.exact and b.exact and (a.const is not None or b.const is not None)) if ps else ANY


def _int_valued(v: Iv) -> bool:
    return all(not math.isinf(x) and float(x).is_integer() for x in (v.lo, v.hi))


# ---------------------------------------------------------------------- sites
@dataclass(frozen=True)
class Site:
    """One index of a slot vector in the source: where, what, and the entries it may touch."""

    where: str                    # function (and its caller)
    file: str
    line: int
    arg: str                      # the slot's name of the vector (``y``, ``dx``)
    size_name: str
    size: int
    text: str                     # the index as written (``r[1]``, ``dx[j + 1]``)
    write: bool
    need: int | None              # entries the index needs (None: not bounded)
    index: Iv | None
    certain: bool                 # on a path that always runs
    exact: bool = True            # the end of ``index`` is a value it takes (not only a bound)

    @property
    def past_end(self) -> bool:
        return self.need is not None and self.need > self.size

    def describe(self) -> str:
        verb = "writes" if self.write else "reads"
        return f"{self.where}, line {self.line} of {self.file}: {verb} {self.text}"

    def index_text(self) -> str:
        if self.index is None or self.need is None:
            return "an index not bounded by constants, loops or declared sizes"
        lo, hi = int(self.index.lo), int(self.index.hi)
        if lo == hi:
            return f"index {lo}"
        return f"index {lo} .. {hi}"


@functools.lru_cache(maxsize=512)
def _parsed(py):
    src = source_of(py)
    tree = ast.parse(src).body[0]
    if not isinstance(tree, ast.FunctionDef):
        return None
    return tree, py.__code__.co_firstlineno, py.__code__.co_filename, _assignments(tree)


def _assignments(tree) -> dict:
    """Name -> the nodes that bind it: ("=", value), ("for", iter), ("unknown", None)."""
    out: dict = {}

    def add(t, how, v):
        if isinstance(t, ast.Name):
            out.setdefault(t.id, []).append((how, v))
        elif isinstance(t, (ast.Tuple, ast.List)):
            if how == "=" and isinstance(v, (ast.Tuple, ast.List)) and len(v.elts) == len(t.elts):
                for a, b in zip(t.elts, v.elts):
                    add(a, "=", b)
            else:
                for i, a in enumerate(t.elts):
                    add(a, "item" if how == "=" else "unknown", (v, i))
        elif isinstance(t, ast.Starred):
            add(t.value, "unknown", None)

    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            for t in node.targets:
                add(t, "=", node.value)
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            add(node.target, "=", node.value)
        elif isinstance(node, ast.AugAssign):
            add(node.target, "unknown", None)
        elif isinstance(node, (ast.For, ast.comprehension)):
            add(node.target, "for" if isinstance(node.target, ast.Name) else "unknown", node.iter)
        elif isinstance(node, ast.NamedExpr):
            add(node.target, "unknown", None)
        elif isinstance(node, (ast.With,)):
            for it in node.items:
                if it.optional_vars is not None:
                    add(it.optional_vars, "unknown", None)
    return out


def _exits(stmts) -> bool:
    """Whether ``stmts`` hold a return, break, continue or raise (not in a nested function)."""
    for s in stmts:
        for n in ast.walk(s):
            if isinstance(n, (ast.Return, ast.Break, ast.Continue, ast.Raise)):
                return True
    return False


_CMP = {ast.Lt: lambda a, b: (a.hi < b.lo, a.lo >= b.hi), ast.LtE: lambda a, b: (a.hi <= b.lo, a.lo > b.hi),
        ast.Gt: lambda a, b: (a.lo > b.hi, a.hi <= b.lo), ast.GtE: lambda a, b: (a.lo >= b.hi, a.hi < b.lo),
        ast.Eq: lambda a, b: (a.const is not None and a.const == b.const, a.hi < b.lo or a.lo > b.hi),
        ast.NotEq: lambda a, b: (a.hi < b.lo or a.lo > b.hi, a.const is not None and a.const == b.const)}


class _Walk:
    """The walk of one function for one binding of its arguments."""

    def __init__(self, sites: list, py, binds: dict, where: str, certain: bool, depth: int, budget=None):
        parsed = _parsed(py)
        self.tree, self.first, self.file, self.assigns = parsed
        self.py, self.sites, self.where, self.certain, self.depth = py, sites, where, certain, depth
        self.binds = binds
        self.budget = [20000] if budget is None else budget      # loop iterations walked one by one, in all
        self.over: dict = {}                  # loop indices inside their loop (narrowed by tests)
        self._busy: set = set()
        self._memo: dict = {}

    # -------------------------------------------------------------- names
    def local(self, name):
        if name in self.over:
            return self.over[name]
        key = (name, tuple(sorted(self.over.items())))
        if key in self._memo:
            return self._memo[key]
        if name in self._busy:
            return None
        self._busy.add(name)
        try:
            vals = [self.binds[name]] if name in self.binds else []
            for how, v in self.assigns.get(name, ()):
                if how == "=":
                    vals.append(self.quiet(v))
                elif how == "item":
                    whole = self.quiet(v[0])
                    vals.append(whole.dims[v[1]] if isinstance(whole, Shape) and v[1] < len(whole.dims)
                                else (whole[v[1]] if isinstance(whole, tuple) and v[1] < len(whole) else None))
                elif how == "for":
                    rng = self.loop_range(v)             # outside its loop: the last value, or none
                    vals.append(None if rng is None else rng.bound())
                else:
                    vals.append(None)
            out = vals[0] if vals else None
            for v in vals[1:]:
                out = _join(out, v) if out is not None and v is not None else None
        finally:
            self._busy.discard(name)
        self._memo[key] = out
        return out

    def quiet(self, e):
        """The value of ``e`` without recording its sites (a name's definition, walked where it stands)."""
        saved, self.sites = self.sites, []
        try:
            return self.ev(e)
        finally:
            self.sites = saved

    def loop_range(self, it):
        """The values a ``for`` target takes over ``it`` (an Iv with lo > hi for an empty range), or None."""
        fn = it.func if isinstance(it, ast.Call) else None
        named = isinstance(fn, ast.Name) and fn.id in ("range", "prange") and fn.id not in self.assigns
        if not ((named or isinstance(fn, ast.Attribute) and fn.attr == "prange") and not it.keywords
                and 1 <= len(it.args) <= 3):
            return None
        args = [self.quiet(a) for a in it.args]
        if not all(isinstance(a, Iv) for a in args):
            return None
        lo, hi = (Iv(0, 0), args[0]) if len(args) == 1 else (args[0], args[1])
        step = args[2].const if len(args) == 3 else 1
        if step is None or step == 0:
            return None
        exact = lo.exact and hi.exact and abs(step) == 1 and (lo if step > 0 else hi).const is not None
        if step > 0:
            return Iv(lo.lo, hi.hi - 1, exact) if lo.hi < hi.lo or lo.lo < hi.hi else Iv(1, 0)
        return Iv(hi.lo + 1, lo.hi, exact) if hi.hi < lo.lo or hi.lo < lo.hi else Iv(1, 0)

    def global_value(self, name):
        g = names_of(self.py)              # closure cells first, then the module's globals
        obj = g[name] if name in g else getattr(builtins, name, None)
        if obj is None:
            return None
        if isinstance(obj, enum.Enum):
            return _num(int(obj.value)) if isinstance(obj.value, int) else None
        n = _num(obj)
        return n if n is not None else Obj(obj)

    # -------------------------------------------------------------- expressions
    def ev(self, e):
        if isinstance(e, ast.Constant):
            return _num(e.value)
        if isinstance(e, ast.Name):
            if e.id in self.binds or e.id in self.assigns or e.id in self.over:
                return self.local(e.id)
            return self.global_value(e.id)
        if isinstance(e, ast.Attribute):
            base = self.ev(e.value)
            if isinstance(base, Rec):
                return base.attr(e.attr)
            if isinstance(base, Vec):
                return Shape((_num(base.n),)) if e.attr == "shape" and base.n is not None else \
                    (_num(base.n) if e.attr == "size" and base.n is not None else None)
            if isinstance(base, Field):
                if e.attr == "shape":
                    return Shape(tuple(Iv(n, n) for n in base.shape))
                return _num(int(np.prod(base.shape))) if e.attr == "size" else None
            if isinstance(base, Obj):
                sub = getattr(base.obj, e.attr, None)
                if isinstance(sub, enum.Enum):
                    return _num(int(sub.value)) if isinstance(sub.value, int) else None
                if sub is None:
                    return None
                return _num(sub) if _num(sub) is not None else Obj(sub)
            return None
        if isinstance(e, ast.Subscript):
            return self.subscript(e, write=False)
        if isinstance(e, ast.BinOp):
            a, b = self.ev(e.left), self.ev(e.right)
            if not (isinstance(a, Iv) and isinstance(b, Iv)):
                return None
            return self.binop(e.op, a, b)
        if isinstance(e, ast.UnaryOp):
            v = self.ev(e.operand)
            if not isinstance(v, Iv):
                return None
            if isinstance(e.op, ast.USub):
                return Iv(-v.hi, -v.lo, v.exact)
            if isinstance(e.op, ast.UAdd):
                return v
            if isinstance(e.op, ast.Not):
                d = self.truth(v)
                return BOOL if d is None else Iv(int(not d), int(not d))
            return None
        if isinstance(e, (ast.Compare, ast.BoolOp)):
            d = self.decide(e)
            return BOOL if d is None else Iv(int(d), int(d))
        if isinstance(e, ast.IfExp):
            d = self.decide(e.test)
            if d is not None:
                return self.ev(e.body if d else e.orelse)
            a, b = self.uncertain(self.ev, e.body), self.uncertain(self.ev, e.orelse)
            return _join(a, b) if a is not None and b is not None else None
        if isinstance(e, ast.Call):
            return self.call(e)
        if isinstance(e, (ast.Tuple, ast.List)):
            return tuple(self.ev(x) for x in e.elts)
        for child in ast.iter_child_nodes(e):       # anything else: its sites, an unknown value
            if isinstance(child, ast.expr):
                self.ev(child)
        return None

    def binop(self, op, a: Iv, b: Iv):
        both = a.exact and b.exact and (a.const is not None or b.const is not None)   # extremes reached together
        if isinstance(op, ast.Add):
            return Iv(a.lo + b.lo, a.hi + b.hi, both)
        if isinstance(op, ast.Sub):
            return Iv(a.lo - b.hi, a.hi - b.lo, both)
        if isinstance(op, ast.Mult):
            return _mul(a, b)
        if isinstance(op, ast.FloorDiv) and b.lo > 0 and not math.isinf(b.lo):
            qs = [a.lo // b.lo, a.lo // b.hi if not math.isinf(b.hi) else (0 if a.lo >= 0 else -1),
                  a.hi // b.lo, a.hi // b.hi if not math.isinf(b.hi) else (0 if a.hi >= 0 else -1)]
            return Iv(min(qs), max(qs), both and b.const is not None) if not any(math.isnan(q) for q in qs) else ANY
        if isinstance(op, ast.Mod) and b.lo > 0 and not math.isinf(b.hi):
            return Iv(0, b.hi - 1, False) if _int_valued(b) else Iv(0, b.hi, False)
        return ANY

    def truth(self, v: Iv):
        if v.lo > 0 or v.hi < 0:
            return True
        if v.lo == v.hi == 0:
            return False
        return None

    def decide(self, e):
        """True / False when the sizes and parameters decide the test ``e``, else None (its sites recorded)."""
        if isinstance(e, ast.BoolOp):
            ds = [self.decide(v) for v in e.values]
            if isinstance(e.op, ast.And):
                return False if False in ds else (True if all(d is True for d in ds) else None)
            return True if True in ds else (False if all(d is False for d in ds) else None)
        if isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.Not):
            d = self.decide(e.operand)
            return None if d is None else not d
        if isinstance(e, ast.Compare):
            vals = [self.ev(e.left)] + [self.ev(c) for c in e.comparators]
            out = True
            for op, a, b in zip(e.ops, vals, vals[1:]):
                if type(op) not in _CMP or not (isinstance(a, Iv) and isinstance(b, Iv)):
                    return None
                yes, no = _CMP[type(op)](a, b)
                if no:
                    return False
                if not yes:
                    out = None
            return out
        v = self.ev(e)
        return self.truth(v) if isinstance(v, Iv) else None

    def narrowed(self, test, positive: bool) -> dict:
        """Loop indices narrowed by ``test`` (``j < n``, ``j >= 1``, ...) on its true (or false) branch."""
        out = {}
        if not (isinstance(test, ast.Compare) and len(test.ops) == 1):
            return out
        left, op, right = test.left, test.ops[0], test.comparators[0]
        flip = {ast.Lt: ast.Gt, ast.Gt: ast.Lt, ast.LtE: ast.GtE, ast.GtE: ast.LtE}
        neg = {ast.Lt: ast.GtE, ast.GtE: ast.Lt, ast.Gt: ast.LtE, ast.LtE: ast.Gt}
        if not isinstance(left, ast.Name) and isinstance(right, ast.Name) and type(op) in flip:
            left, right, op = right, left, flip[type(op)]()
        if not (isinstance(left, ast.Name) and left.id in self.over and type(op) in neg):
            return out
        kind = type(op) if positive else neg[type(op)]
        v, b = self.over[left.id], self.quiet(right)
        if not isinstance(v, Iv) or not isinstance(b, Iv):
            return out
        if kind is ast.Lt:
            out[left.id] = Iv(v.lo, min(v.hi, b.hi - 1), False)
        elif kind is ast.LtE:
            out[left.id] = Iv(v.lo, min(v.hi, b.hi), False)
        elif kind is ast.Gt:
            out[left.id] = Iv(max(v.lo, b.lo + 1), v.hi, False)
        else:
            out[left.id] = Iv(max(v.lo, b.lo), v.hi, False)
        return out

    def uncertain(self, f, *args):
        saved, self.certain = self.certain, False
        try:
            return f(*args)
        finally:
            self.certain = saved

    def subscript(self, e, write: bool, also_read: bool = False):
        base = self.ev(e.value)
        if isinstance(base, Vec):
            if isinstance(e.slice, ast.Slice):
                lo = self.ev(e.slice.lower) if e.slice.lower is not None else Iv(0, 0)
                hi = self.ev(e.slice.upper) if e.slice.upper is not None else None
                if e.slice.step is not None:
                    self.ev(e.slice.step)
                off = int(lo.const) if isinstance(lo, Iv) and lo.const is not None and lo.const >= 0 \
                    and base.off is not None and base.n is not None and _int_valued(lo) else None
                if off is None:
                    return Vec(base.arg, base.size_name, base.size, None, None)
                end = base.n if hi is None else (min(int(hi.const), base.n) if isinstance(hi, Iv) and hi.const is not None
                                                 and _int_valued(hi) and hi.const >= 0 else None)
                n = None if end is None else max(end - off, 0)
                return Vec(base.arg, base.size_name, base.size, base.off + min(off, base.n), n)
            idx = self.ev(e.slice)
            self.site(e, base, idx if isinstance(idx, Iv) else None, write)
            if also_read:
                self.site(e, base, idx if isinstance(idx, Iv) else None, False)
            return ANY
        if isinstance(e.slice, ast.Slice):
            for x in (e.slice.lower, e.slice.upper, e.slice.step):
                if x is not None:
                    self.ev(x)
            return None
        idx = self.ev(e.slice)
        if isinstance(base, (Shape, tuple)):
            items = base.dims if isinstance(base, Shape) else base
            if isinstance(idx, Iv) and idx.const is not None and _int_valued(idx) and -len(items) <= idx.const < len(items):
                return items[int(idx.const)]
            return None
        if isinstance(base, Field):
            if isinstance(idx, tuple) and len(idx) == len(base.shape) or len(base.shape) == 1:
                return base.values
            return Field(base.shape[1:], base.values)
        return None

    def site(self, e, vec: Vec, idx: Iv | None, write: bool):
        need = None
        if idx is not None and vec.off is not None and _int_valued(idx) and idx.lo <= idx.hi:
            if vec.off == 0:
                need = int(max(idx.hi + 1, -idx.lo if idx.lo < 0 else 0))
            elif idx.lo >= 0:
                need = int(vec.off + idx.hi + 1)
        if idx is not None and idx.lo > idx.hi:
            return                                   # in a loop that does not run
        self.sites.append(Site(self.where, self.file, self.first + e.lineno - 1, vec.arg, vec.size_name, vec.size,
                               ast.unparse(e), write, need, idx if need is not None else None, self.certain,
                               bool(idx is not None and idx.exact)))

    def call(self, e: ast.Call):
        f = self.ev(e.func) if not isinstance(e.func, ast.Name) or e.func.id in self.assigns else \
            self.global_value(e.func.id)
        args = [self.ev(a) for a in e.args]
        kw = {k.arg: self.ev(k.value) for k in e.keywords}
        obj = f.obj if isinstance(f, Obj) else None
        if obj is len and len(args) == 1:
            a = args[0]
            if isinstance(a, Vec):
                return _num(a.n) if a.n is not None else None
            if isinstance(a, Field):
                return _num(a.shape[0])
            return None
        if obj in (int, np.int64, np.int32, np.intp, round, math.floor, math.trunc) and len(args) == 1:
            a = args[0]
            if isinstance(a, Iv):
                g = math.trunc if obj in (int, np.int64, np.int32, np.intp, math.trunc) else \
                    (math.floor if obj is math.floor else round)
                return Iv(*(g(x) if not math.isinf(x) else x for x in (a.lo, a.hi)), a.exact)
            return None
        if obj is math.ceil and len(args) == 1 and isinstance(args[0], Iv):
            return Iv(*(math.ceil(x) if not math.isinf(x) else x for x in (args[0].lo, args[0].hi)), args[0].exact)
        if obj in (min, max) and len(args) >= 2 and all(isinstance(a, Iv) for a in args):
            pick = min if obj is min else max
            return Iv(pick(a.lo for a in args), pick(a.hi for a in args),
                      all(a.exact for a in args) and sum(a.const is None for a in args) <= 1)
        if obj is abs and len(args) == 1 and isinstance(args[0], Iv):
            a = args[0]
            if a.lo >= 0:
                return a
            if a.hi <= 0:
                return Iv(-a.hi, -a.lo, a.exact)
            return Iv(0, max(-a.lo, a.hi), False)
        py = python_function(obj)[0] if obj is not None else None
        if py is not None and self.depth < 20:
            try:
                parsed = _parsed(py)
            except (OSError, TypeError, SyntaxError):
                parsed = None
            if parsed is not None:
                params = [a.arg for a in parsed[0].args.args]
                binds = {p: v for p, v in zip(params, args) if v is not None}
                binds.update({k: v for k, v in kw.items() if k in params and v is not None})
                line = self.first + e.lineno - 1
                where = f"{py.__module__}.{py.__qualname__} (called from {self.where.split(' (called')[0]}, line {line})"
                _Walk(self.sites, py, binds, where, self.certain, self.depth + 1, self.budget).run(parsed[0].body)
        return None

    # -------------------------------------------------------------- statements
    def run(self, stmts) -> None:
        saved = self.certain
        for s in stmts:
            ends = self.stmt(s)
            if ends == "always":
                break
            if ends == "maybe":
                self.certain = False
        self.certain = saved

    def stmt(self, s):
        """Walk one statement; "always" when it always ends the block, "maybe" when it may."""
        if isinstance(s, ast.Assign):
            self.ev(s.value)
            for t in s.targets:
                self.target(t)
            return None
        if isinstance(s, ast.AnnAssign):
            if s.value is not None:
                self.ev(s.value)
                self.target(s.target)
            return None
        if isinstance(s, ast.AugAssign):
            self.ev(s.value)
            if isinstance(s.target, ast.Subscript):
                self.subscript(s.target, write=True, also_read=True)
            return None
        if isinstance(s, ast.Expr):
            self.ev(s.value)
            return None
        if isinstance(s, ast.If):
            d = self.decide(s.test)
            if d is not None:
                branch = s.body if d else s.orelse
                self.run(branch)
                return "maybe" if _exits(branch) else None
            saved = dict(self.over)
            for branch, positive in ((s.body, True), (s.orelse, False)):
                self.over.update(self.narrowed(s.test, positive))
                self.uncertain(self.run, branch)
                self.over = dict(saved)
            return "maybe" if _exits(s.body) or _exits(s.orelse) else None
        if isinstance(s, ast.For):
            self.ev(s.iter)
            rng = self.loop_range(s.iter)
            if rng is not None and rng.lo > rng.hi:
                return None                          # the loop does not run
            saved = dict(self.over)
            sure = rng is not None and not _exits(s.body)
            walk = self.run if sure else (lambda b: self.uncertain(self.run, b))
            if isinstance(s.target, ast.Name) and any(isinstance(n, ast.Name) and n.id == s.target.id
                                                      and isinstance(n.ctx, ast.Store)
                                                      for b in s.body for n in ast.walk(b)):
                self.over.pop(s.target.id, None)         # reassigned in the body: every value it is given
                walk(s.body)
            elif isinstance(s.target, ast.Name) and rng is not None and rng.exact and _int_valued(rng) \
                    and rng.hi - rng.lo < ENUMERATE and self.budget[0] > rng.hi - rng.lo:
                self.budget[0] -= int(rng.hi - rng.lo + 1)
                for v in range(int(rng.lo), int(rng.hi) + 1):   # each value in turn: indices stay constants
                    self.over[s.target.id] = Iv(v, v)
                    walk(s.body)
            else:
                if isinstance(s.target, ast.Name):
                    self.over[s.target.id] = rng
                walk(s.body)
            self.over = saved
            self.uncertain(self.run, s.orelse)
            return "maybe" if any(isinstance(n, (ast.Return, ast.Raise)) for b in s.body for n in ast.walk(b)) else None
        if isinstance(s, ast.While):
            self.ev(s.test)
            self.uncertain(self.run, s.body)
            self.uncertain(self.run, s.orelse)
            return "maybe" if any(isinstance(n, (ast.Return, ast.Raise)) for b in s.body for n in ast.walk(b)) else None
        if isinstance(s, ast.Return):
            if s.value is not None:
                self.ev(s.value)
            return "always"
        if isinstance(s, (ast.Break, ast.Continue, ast.Raise)):
            return "always"
        if isinstance(s, (ast.Pass, ast.Global, ast.Nonlocal, ast.Import, ast.ImportFrom, ast.FunctionDef)):
            return None
        for child in ast.iter_child_nodes(s):        # with, try, match ...: their sites, none of them sure
            if isinstance(child, ast.expr):
                self.uncertain(self.ev, child)
            elif isinstance(child, ast.stmt):
                self.uncertain(self.run, [child])
        return "maybe"

    def target(self, t):
        if isinstance(t, ast.Subscript):
            self.subscript(t, write=True)
        elif isinstance(t, (ast.Tuple, ast.List)):
            for x in t.elts:
                self.target(x)
        elif isinstance(t, ast.Starred):
            self.target(t.value)


# ---------------------------------------------------------------------- the sites of a slot
def sites(fn, slot: str, sizes: dict, record, where: str) -> list[Site]:
    """Every index of a slot vector in ``fn`` (the function in ``slot``, named ``where`` in messages) and in
    the functions it calls, evaluated with ``sizes`` ({"nx": 2, ...}) and the parameter rows ``record``."""
    py = python_function(fn)[0] if fn is not None else None
    if py is None:
        return []
    try:
        parsed = _parsed(py)
    except (OSError, TypeError, SyntaxError):
        return []                                    # no source: nothing to read (numba says what it can)
    if parsed is None:
        return []
    tree = parsed[0]
    params = [a.arg for a in tree.args.args]
    binds = {}
    for p, (arg, size) in zip(params, ARGS[slot]):
        if size == "rec":
            binds[p] = Rec(np.atleast_1d(record))
        elif size is None:
            binds[p] = ANY
        elif size in sizes:
            binds[p] = Vec(arg, size, int(sizes[size]), 0, int(sizes[size]))
    out: list = []
    _Walk(out, py, binds, where, True, 0).run(tree.body)
    return _merged(out)


def _merged(found) -> list[Site]:
    """One site per place in the source (a loop walked value by value gives one per value): the index range
    over all of them, and the one that decides (refused, else unbounded, else the largest)."""
    groups: dict = {}
    for s in found:
        groups.setdefault((s.where, s.file, s.line, s.text, s.write, s.arg), []).append(s)
    out = []
    for group in groups.values():
        refused = [s for s in group if s.past_end and s.certain and s.exact]
        unbounded = [s for s in group if s.need is None]
        pick = max(refused, key=lambda s: s.need) if refused else (unbounded[0] if unbounded else
                                                                    max(group, key=lambda s: s.need))
        known = [s.index for s in group if s.index is not None]
        if pick.index is not None and len(known) > 1:
            pick = replace(pick, index=Iv(min(i.lo for i in known), max(i.hi for i in known)))
        out.append(pick)
    return out


@dataclass(frozen=True)
class Part:
    """One component function of a run and what each of its sizes is, for messages."""

    slot: str                     # the kernel slot (``ctrl_step``)
    fn: object
    where: str                    # ``mymotor.laws.SuperTwisting.step``
    record: object
    origin: dict                  # size name -> where the size comes from ("the plant DCMotor measures 2 values")
    fix: dict                     # size name -> callable(need) -> the fix


def check(parts, sizes: dict) -> list[Site]:
    """Refuse (:class:`SizeError`) the first index that is past its vector on a path that always runs;
    return the sites left unproven (not bounded, or past the end on a path that may not run)."""
    unproven = []
    for part in parts:
        for s in sites(part.fn, part.slot, sizes, part.record, part.where):
            if s.past_end and s.certain and s.exact:
                n = "entry" if s.size == 1 else "entries"
                raise SizeError(
                    f"{s.describe()} ({s.index_text()}: needs {s.size_name} >= {s.need}), but {s.arg} has "
                    f"{s.size_name} = {s.size} {n} here ({part.origin.get(s.size_name, 'the run gives it so')}). "
                    f"Fix: {part.fix[s.size_name](s.need, s.arg) if s.size_name in part.fix else 'index it within its size'}.")
            if s.need is None or s.past_end:
                unproven.append(s)
    return unproven


def unproven_text(unproven) -> str:
    """The unproven sites, for a message (at most three)."""
    parts = [f"{s.describe()} ({s.index_text()}; {s.arg} has {s.size_name} = {s.size})" for s in unproven[:3]]
    more = f" and {len(unproven) - 3} more" if len(unproven) > 3 else ""
    return "; ".join(parts) + more


# ---------------------------------------------------------------------- the run's parts
def _plural(n: int, one: str, many: str | None = None) -> str:
    return f"{n} {one if n == 1 else (many or one + 's')}"


def law_parts(ctrl, record, y_origin: str, r_origin: str, y_fix, r_fix) -> list[Part]:
    """The controller's init and step, with the origins and fixes of ``y`` and ``r`` given by the caller."""
    cls = type(ctrl)
    cn = cls.__name__
    origin = {"ny": y_origin, "nr": r_origin, "nz": f"{cn} declares {_plural(ctrl.nz, 'state name')}",
              "nu": f"{cn} declares nu = {ctrl.nu}"}
    fix = {"ny": y_fix, "nr": r_fix,
           "nz": lambda k, a: f"give {cn} {k} state_names (one per entry of z), or index {a} below {ctrl.nz}",
           "nu": lambda k, a: f"declare nu = {k} on {cn} for a plant of {k} inputs, or index u below {ctrl.nu}"}
    return [Part(slot, _slot_function(cls, s), f"{cls.__module__}.{cls.__qualname__}.{s}", record, origin, fix)
            for s, slot in (("init", "ctrl_init"), ("step", "ctrl_step"))]


def _slot_function(cls, slot: str):
    """The function in ``slot``, or None where the class has none (the kernel's build says so)."""
    try:
        return cls.slot_function(slot)
    except AttributeError:
        return None


def law_fixes(ctrl):
    """(fix of ny, fix of nr) of a controller that reads past what it is given."""
    cn = type(ctrl).__name__

    def y_fix(k, a="y"):
        return (f"declare ny = {k} on {cn} (it reads y[{k - 1}]) and give it a measurement of {k} values, or index "
                f"y below the measurement's length")

    def r_fix(k, a="r"):
        return (f"declare nr = {k} on {cn} (it reads r[{k - 1}]) and give it a reference of {k} channels, or index "
                f"r below the reference's length")
    return y_fix, r_fix


def run_parts(plant, ctrl, ref, dist, act, recs, given_reference: bool) -> list[Part]:
    """The component functions of a :func:`~robustctl.engine.simulate.simulate` run (records ``recs``:
    plant, controller, reference, disturbance, actuator rows) with the origin of every size."""
    pn, rn = type(plant).__name__, type(ref).__name__
    y_origin = (f"the plant {pn} measures {_plural(plant.ny, 'output')}" if plant.has_output else
                f"the plant {pn} has {_plural(plant.nx, 'state')}, measured as y")
    if ctrl.ny is not None:
        y_origin = f"{type(ctrl).__name__} declares ny = {ctrl.ny}; {y_origin}"
    r_origin = f"the reference {rn} has {_plural(ref.nr, 'channel')}" if given_reference else "no reference is given"
    if ctrl.nr is not None:
        r_origin = f"{type(ctrl).__name__} declares nr = {ctrl.nr}; {r_origin}"
    parts = law_parts(ctrl, recs[1], y_origin, r_origin, *law_fixes(ctrl))
    own = {"nx": f"{pn} declares {_plural(plant.nx, 'state name')}",
           "nu": f"{pn} declares {_plural(plant.nu, 'input name')}",
           "nd": f"{pn} takes nd = {plant.nd}", "ny": f"{pn} declares {_plural(plant.ny, 'output name')}"
           if plant.has_output else f"the plant {pn} is measured as its {plant.nx} states"}
    fixes = {"nx": lambda k, a: f"give {pn} {k} state_names, or index {a} below {plant.nx}",
             "nu": lambda k, a: f"give {pn} {k} input_names, or index {a} below {plant.nu}",
             "nd": lambda k, a: f"declare nd = {k} on {pn}, or index {a} below {plant.nd}",
             "ny": lambda k, a: f"give {pn} {k} output_names, or index {a} below {plant.ny}"}
    for comp, rec, names in ((plant, recs[0], ("deriv", "output")), (ref, recs[2], ("ref",)),
                             (dist, recs[3], ("dist",)), (act, recs[4], ("act",))):
        cls = type(comp)
        cn = cls.__name__
        origin, fix = dict(own), dict(fixes)
        if comp is ref:
            origin["nr"] = f"{cn} declares nr = {ref.nr}"
            fix["nr"] = lambda k, a, cn=cn, n=ref.nr: f"declare nr = {k} on {cn}, or index {a} below {n}"
        if comp is dist:
            origin["nd"] = f"the plant {pn} takes nd = {plant.nd}"
            fix["nd"] = lambda k, a, cn=cn: (f"give {cn} nd = {k} channels for a plant that takes {k}, or index {a} "
                                             f"below {plant.nd}")
        if comp is act:
            origin["nu"] = f"the plant {pn} takes nu = {plant.nu} inputs"
            fix["nu"] = lambda k, a: f"index {a} below {plant.nu} (the plant's inputs)"
        for s in names:
            slot = TEMPLATE_OF[s]
            if s == "output" and not plant.has_output:
                continue
            parts.append(Part(slot, _slot_function(cls, s), f"{cls.__module__}.{cls.__qualname__}.{s}", rec, origin, fix))
    return parts


_WARNED: set = set()
#: the runs already checked (component classes, sizes, records) -> their unproven indices
_CHECKED: dict = {}


def check_run(plant, ctrl, ref, dist, act, recs, sizes: dict, given_reference: bool) -> None:
    """:func:`check` of a simulate run: refuse a definite overrun; warn once per combination about an index
    left unproven (the batch engine does not check it at run time: the step API does)."""
    import warnings
    key = (tuple(type(c) for c in (plant, ctrl, ref, dist, act)), tuple(sorted(sizes.items())), given_reference,
           tuple((r.dtype, hash(r.tobytes())) for r in recs))
    unproven = _CHECKED.get(key)
    if unproven is None:
        unproven = check(run_parts(plant, ctrl, ref, dist, act, recs, given_reference), sizes)
        if len(_CHECKED) > 256:
            _CHECKED.clear()
        _CHECKED[key] = unproven
    if unproven:
        key = tuple((s.where, s.line, s.text) for s in unproven)
        if key not in _WARNED:
            _WARNED.add(key)
            warnings.warn(f"cannot prove these indices within their vectors: {unproven_text(unproven)}. The batch "
                          f"engine does not check them while it runs; Controller.stepper does (and "
                          f"ROBUSTCTL_BOUNDSCHECK=1 runs the numba builds with bounds checks: a sample that indexes "
                          f"past a vector on the scalar kernel then stops with status raised)", SizeWarning, stacklevel=3)


class SizeWarning(UserWarning):
    """An index of a slot vector that the walk of the source cannot bound."""
