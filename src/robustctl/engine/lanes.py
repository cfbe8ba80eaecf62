"""Source-to-source transform of component slot functions into *lane* form, for the blocked kernel.

The scalar engine calls a slot once per sample: ``deriv(t, x, u, d, p, dx)`` with 1-D arrays and
one parameter record. The blocked engine (:mod:`.blocked`) advances a block of up to 32 samples
together, with its state stored structure-of-arrays: ``x[k, j]`` is state ``k`` of lane ``j``.
This module rewrites the Python source of each slot function, and of every function it calls,
into a function of one lane ``_rc_j`` of a block, which the generated kernel (:mod:`.blockgen`)
inlines into its loops over the 32 lanes (LLVM then vectorises each loop across the lanes):

* the slot ``deriv`` becomes ``lane_plant_deriv(t, x, u, d, dx, _rc_F_p, _rc_I_p, _rc_j)``, and so on;
* a loop over a constant range (at most 16 iterations) is unrolled, its index a constant in each copy,
  and the length of a per-sample vector (``x.shape[0]``) is the constant it has in this combination;
* a per-sample array argument indexed ``x[k]`` becomes ``x[k * 32 + _rc_j]``: the block passes flat
  arrays of rows of 32 lanes, and a constant row stride lets LLVM prove the rows apart (no run-time
  overlap checks), so the lane loop vectorises;
* a record field ``p.m`` (any nesting, ``p.params.m``) becomes a load from the block's parameter
  table, ``_rc_F_p[3 * 32 + _rc_j]`` (floats) or ``_rc_I_p[_rc_j]`` (ints, flags, enumerations);
  a vector or matrix field ``p.K[i, j]`` becomes row ``5 + i * 4 + j`` of that table and
  ``p.K.shape[0]`` its declared size;
* a function it calls (a plain Python or numba function) is rewritten the same way, once per
  combination of what its arguments are (lane array, record, record field or plain value), and
  inlined by numba (``inline="always"``);
* ``math.cos``, ``math.sin``, ``math.log``, ``np.cos``, ``np.sin``, ``np.log`` and ``np.sign``
  become the arithmetic versions of :mod:`.vmath`, which LLVM vectorises across lanes;
* a bare ``return`` in a slot ends that lane's call (a slot returns no value).

What it cannot rewrite raises :class:`Unsupported` naming the function and the construct (a
``while`` loop, a loop over anything but ``range``, a whole per-sample array passed to a library
function, an assignment to a parameter, a closure, a nested function...); the engine then uses
the scalar kernel for that combination and says so once.

Two variants are generated from one source: *fast* (the vectorised functions, which flag an
argument outside their reduction range through the processor's overflow and invalid-operation
flags, :func:`~robustctl.engine.vmath.fp_flag_clear`) and
*safe* (the same arithmetic, with the C library's value outside that range). The engine runs the
fast variant and, if a lane function raised the flag, reruns the batch with the safe one (compiled
only then), so the result is always the safe variant's, whichever samples share a block. The fast
module may also hold *small* forms of the plant's derivative and the law's step
(``small_<slot>``: sine and cosine for arguments within +-3 rad, half the work, the same bits there,
:func:`~robustctl.engine.vmath.vcos_small`), which the generated loop tries first in each period.
"""
from __future__ import annotations

import ast
import builtins
import functools
import math
import types
from dataclasses import dataclass

import numpy as np

from .footprint import ARGS
from .contract import BY_TEMPLATE, lane_roles
from .linker import python_function, source_of

__all__ = ["Unsupported", "Layout", "ROLES", "generate"]


class Unsupported(Exception):
    """A construct the lane transform does not handle (the message names function and construct)."""


#: per slot: the role of each argument (lane: per-sample array; plain: shared value; rec: the parameter record)
ROLES = {t: lane_roles(t) for t in ("plant_deriv", "ctrl_init", "ctrl_step", "dist_eval", "act_eval")}
#: the record of each slot: its table names in the generated code
ROOT = {"plant_deriv": "p", "ctrl_init": "c", "ctrl_step": "c", "dist_eval": "q", "act_eval": "a"}

#: the small variant's functions (the others are the fast variant's)
_SMALL = {"vcos": "vcos_small", "vsin": "vsin_small"}
_VMATH = {(math, "cos"): "vcos", (math, "sin"): "vsin", (math, "log"): "vlog",
          (np, "cos"): "vcos", (np, "sin"): "vsin", (np, "log"): "vlog", (np, "sign"): "vsign",
          (math, "sqrt"): "vsqrt", (np, "sqrt"): "vsqrt"}
#: library functions kept as they are (on plain values)
_LIBRARY_OK = {"math", "numpy", "builtins"}


# ------------------------------------------------------------------ record layouts
@dataclass(frozen=True)
class Leaf:
    table: str        # "F" (float64) or "I" (int64)
    offset: int
    shape: tuple


class Layout:
    """Where each field of a record dtype lives in the flat float / int tables (one column per lane)."""

    def __init__(self, dtype: np.dtype):
        self.dtype = dtype
        self.leaves: dict[tuple, Leaf] = {}
        self.records: set[tuple] = {()}
        self.nF = self.nI = 0
        self._walk(dtype, ())

    def _walk(self, dt, path):
        for name in dt.names:
            sub = dt.fields[name][0]
            p = path + (name,)
            base, shape = (sub.subdtype if sub.subdtype is not None else (sub, ()))
            if base.names is not None:
                if shape:
                    raise Unsupported(f"an array of records ({'.'.join(p)})")
                self.records.add(p)
                self._walk(base, p)
                continue
            size = int(np.prod(shape)) if shape else 1
            if base.kind == "f":
                self.leaves[p] = Leaf("F", self.nF, tuple(shape))
                self.nF += size
            elif base.kind in "iub":
                self.leaves[p] = Leaf("I", self.nI, tuple(shape))
                self.nI += size
            else:
                raise Unsupported(f"a {base} field ({'.'.join(p)})")

    def field_map(self, root: str) -> list[str]:
        """Comment lines naming each field's rows in the tables of record ``root`` (``_rc_F_<root>``,
        ``_rc_I_<root>``): the generated code reads a field as ``_rc_F_c[(row + j) * 32 + _rc_j]`` and this map
        says which field ``row`` is (the generated module carries it, so a reader can tell ``beta`` from
        ``k1``)."""
        out = []
        for path, leaf in sorted(self.leaves.items(), key=lambda kv: (kv[1].table, kv[1].offset)):
            n = int(np.prod(leaf.shape)) if leaf.shape else 1
            rows = str(leaf.offset) if n == 1 else f"{leaf.offset}-{leaf.offset + n - 1}"
            shape = "" if not leaf.shape else f" {list(leaf.shape)}"
            out.append(f"#   _rc_{leaf.table}_{root} row {rows}: {'.'.join(path)}{shape}")
        return out

    def tables(self, recs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(float table (nF, rows), int table (nI, rows)) of a record array, C-contiguous."""
        rows = recs.shape[0]
        F = np.zeros((max(self.nF, 1), rows))
        I = np.zeros((max(self.nI, 1), rows), dtype=np.int64)
        for path, leaf in self.leaves.items():
            v = recs
            for name in path:
                v = v[name]
            v = np.asarray(v).reshape(rows, -1).T
            (F if leaf.table == "F" else I)[leaf.offset:leaf.offset + v.shape[0]] = v
        return F, I


# ------------------------------------------------------------------ bindings of names inside a function
@dataclass(frozen=True)
class B:
    kind: str                 # "lane", "plain", "rec", "field"
    root: str = ""
    path: tuple = ()
    size: int = -1            # of a lane array: its number of rows

    def key(self):
        return (self.kind, self.root, self.path, self.size)


PLAIN = B("plain")
#: a plain value that is the same for the whole run (see _FunctionTransform.invariant)
INVARIANT = B("plain", path=("invariant",))
LANE = B("lane")


def _const(v):
    return ast.Constant(value=v)


def _numbers(g) -> bool:
    """A tuple, list or NumPy array of numbers (a module-level table)."""
    if isinstance(g, np.ndarray):
        return g.dtype.kind in "iuf"
    return isinstance(g, (tuple, list)) and all(isinstance(v, (int, float, np.integer, np.floating))
                                                and not isinstance(v, bool) for v in g)


def _name(n, ctx=None):
    return ast.Name(id=n, ctx=ctx or ast.Load())


class _Gen:
    """One generated module: the lane functions of one combination, in one variant."""

    def __init__(self, layouts: dict, variant: str, width: int, share=None, tag=None):
        self.layouts = layouts            # root -> Layout
        self.width = width                # lanes per block: the row stride of every flat lane array
        self.variant = variant            # "small", "fast" or "safe"
        self.funcs: list[str] = []        # generated source, in order of definition
        self.specs: dict = {}             # (id(py), bindings key) -> generated name
        self.globals: dict = {}           # alias -> object
        self.allocates: dict = {}         # generated name -> whether it (or what it calls) makes arrays
        self.trig: dict = {}              # generated name -> whether it (or what it calls) takes a sine or cosine
        self._galias: dict = {}           # id(obj) -> alias
        self.notes: list = []
        #: root -> {float-table offset of a scalar field some code divides by: its row in ``_rc_R_<root>``}
        #: (the generated loop computes the reciprocals once per block)
        self.recips: dict = {}
        self.tag = dict(safe="s").get(variant, "") if tag is None else tag    # in the helpers' names
        #: a second variant in the same module (the small one): the same aliases and reciprocal rows, and
        #: ``share``'s functions where they take no sine or cosine (the same code: one compile)
        self.share = share
        if share is not None:
            self.globals, self._galias, self.recips = share.globals, share._galias, share.recips
            self.allocates, self.trig = share.allocates, share.trig

    def tables(self, root: str) -> list:
        """The per-lane tables a function of record ``root`` takes: floats, ints (and reciprocals)."""
        return [f"_rc_F_{root}", f"_rc_I_{root}", f"_rc_R_{root}"]

    # -- globals
    def alias(self, obj, hint: str) -> str:
        key = id(obj)
        if key not in self._galias:
            a = f"_rc_g{len(self._galias)}_{hint}"
            self._galias[key] = a
            self.globals[a] = obj
        return self._galias[key]

    def vname(self, base: str) -> str:
        if self.variant == "small":
            return _SMALL.get(base, base)
        return base if self.variant == "fast" else base + "_safe"

    # -- functions
    def slot(self, slot: str, fn, sizes: tuple, prefix: str = "lane") -> str:
        py, _ = python_function(fn)
        roles = ROLES[slot]
        root = ROOT[slot]
        names = [a.name for a in BY_TEMPLATE[slot].args]
        binds = [B("rec", root, ()) if r == "rec" else (B("lane", size=n) if r == "lane" else
                                                      INVARIANT if a == "Ts" else PLAIN)
                 for r, n, a in zip(roles, sizes, names)]
        return self._function(py, binds, slot=True, name=f"{prefix}_{slot}")

    def _function(self, py, binds, slot=False, name=None) -> str:
        key = (id(py), tuple(b.key() for b in binds), slot)
        if key in self.specs:
            return self.specs[key]
        if self.share is not None and not slot and key in self.share.specs \
                and not self.trig[self.share.specs[key]]:
            return self.share.specs[key]
        if len(self.specs) > 200:
            raise Unsupported(f"{py.__qualname__}: more than 200 specialised functions (recursion?)")
        where = f"{py.__module__}.{py.__qualname__}"
        if py.__closure__:
            raise Unsupported(f"{where} is a closure")
        try:
            src = source_of(py)
        except (OSError, TypeError) as e:
            raise Unsupported(f"{where} has no source to rewrite ({e})") from None
        tree = ast.parse(src)
        fdef = tree.body[0]
        if not isinstance(fdef, ast.FunctionDef):
            raise Unsupported(f"{where} is not a def")
        a = fdef.args
        if a.vararg or a.kwarg or a.kwonlyargs or a.posonlyargs or a.defaults:
            raise Unsupported(f"{where} has default, keyword-only or variable arguments")
        params = [x.arg for x in a.args]
        if len(params) != len(binds):
            raise Unsupported(f"{where} takes {len(params)} arguments, called with {len(binds)}")
        if name is None:
            name = f"_rc_h{self.tag}{len(self.specs)}_{py.__name__}"
        gname = name
        self.specs[key] = gname
        roots = sorted({b.root for b in binds if b.kind in ("rec", "field")})
        ft = _FunctionTransform(self, py, where, dict(zip(params, binds)), slot, fdef)
        body = [s for s in fdef.body if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant))]
        body = ft.stmts(body)
        self.allocates[gname] = ft.allocates
        self.trig[gname] = ft.trig
        keep = [p for p, b in zip(params, binds) if b.kind in ("lane", "plain")]
        extra = [t for r in roots for t in self.tables(r)]
        args = keep + extra + ["_rc_j"]
        new = ast.FunctionDef(name=gname, args=ast.arguments(posonlyargs=[], args=[ast.arg(arg=x) for x in args],
                                                            kwonlyargs=[], kw_defaults=[], defaults=[]),
                              body=body or [ast.Pass()], decorator_list=[], returns=None, type_params=[])
        ast.fix_missing_locations(new)
        # a function that makes no arrays compiles without reference counting (none inside the lane loop)
        deco = "@_rc_njit_inline" + ("_nrt" if ft.allocates else "")
        self.funcs.append(f"# from {where}\n{deco}\n{ast.unparse(new)}\n")
        return gname


#: loops over a constant range of at most this many iterations are unrolled (LLVM vectorises only
#: innermost loops: the lane loop must hold straight-line code; ``if j == 0`` then folds)
UNROLL = 16


def _breaks(body) -> bool:
    """Whether ``body`` has a break or continue of this loop (not of a nested one)."""
    for s in body:
        if isinstance(s, (ast.Break, ast.Continue)):
            return True
        if isinstance(s, (ast.For, ast.While)):
            continue
        for f in ("body", "orelse"):
            if isinstance(getattr(s, f, None), list) and _breaks(getattr(s, f)):
                return True
    return False


def _stores(py) -> dict:
    """Name -> how many times the source of ``py`` assigns it."""
    stores: dict = {}
    for node in ast.walk(ast.parse(source_of(py))):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            stores[node.id] = stores.get(node.id, 0) + 1
    return stores


def _assigns(body, v) -> bool:
    return any(isinstance(n, ast.Name) and n.id == v and isinstance(n.ctx, ast.Store)
               for s in body for n in ast.walk(s))


def _fold(e):
    """Constant-fold integer arithmetic on constants (sizes and offsets known at generation)."""
    if isinstance(e, ast.BinOp) and isinstance(e.left, ast.Constant) and isinstance(e.right, ast.Constant):
        ops = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
               ast.FloorDiv: lambda a, b: a // b, ast.Mod: lambda a, b: a % b}
        a, b = e.left.value, e.right.value
        if type(e.op) in ops and type(a) is int and type(b) is int and not (isinstance(e.op, (ast.FloorDiv, ast.Mod))
                                                                             and b == 0):
            return _const(ops[type(e.op)](a, b))
    return e


class _FunctionTransform:
    def __init__(self, gen: _Gen, py, where: str, binds: dict, slot: bool, tree: ast.FunctionDef):
        self.gen, self.py, self.where, self.slot, self.tree = gen, py, where, slot, tree
        self.binds = dict(binds)
        self.stores = _stores(py)
        self.locals = set(binds) | set(self.stores)
        self.loop_depth = 0
        self.consts: dict = {}                 # locals assigned once, to a constant
        self.allocates = False                 # calls a NumPy function (which may make an array)
        self.trig = False                      # calls sin or cos (which have small forms)
        self._visiting: set = set()            # locals whose invariance is being decided

    def no(self, what: str):
        raise Unsupported(f"{self.where}: {what}")

    # ---------------------------------------------------------------- statements
    def stmts(self, body):
        out = []
        for s in body:
            r = self.stmt(s)
            if r is None:
                continue
            out.extend(r if isinstance(r, list) else [r])
        return out

    def stmt(self, s):
        if isinstance(s, ast.Assign):
            if len(s.targets) == 1 and isinstance(s.targets[0], ast.Name):
                b = self.binding_of(s.value)
                n = s.targets[0].id
                if b is not None and b.kind in ("rec", "field") and self._only_alias(n, b):
                    old = self.binds.get(n)
                    if old is not None and old != b:
                        self.no(f"{n} names two different parameters")
                    self.binds[n] = b                   # an alias of a record or field: resolved at generation
                    return None
                if self.binds.get(n, PLAIN).kind != "plain":
                    self.no(f"assigns to the argument {n}")
                v = _fold(self.expr(s.value))
                if isinstance(v, ast.Constant) and self.stores.get(n) == 1 and n not in self.binds:
                    self.consts[n] = v.value
                return ast.Assign(targets=[s.targets[0]], value=v)
            t = s.targets[0] if len(s.targets) == 1 else None
            if (isinstance(t, ast.Tuple) and isinstance(s.value, ast.Tuple) and len(t.elts) == len(s.value.elts)
                    and all(isinstance(n, ast.Name) and self.stores.get(n.id) == 1 and n.id not in self.binds
                            for n in t.elts)):
                bs = [self.binding_of(c) for c in s.value.elts]
                if all(x is not None and x.kind in ("rec", "field") for x in bs):
                    for n, x in zip(t.elts, bs):        # a, b = p.a, p.b: aliases, as one at a time
                        self.binds[n.id] = x
                    return None
            v = self.expr(s.value)
            if (isinstance(t, ast.Tuple) and isinstance(v, ast.Tuple) and len(t.elts) == len(v.elts)
                    and all(isinstance(n, ast.Name) for n in t.elts)):
                for n, c in zip(t.elts, v.elts):
                    if isinstance(c, ast.Constant) and self.stores.get(n.id) == 1 and n.id not in self.binds:
                        self.consts[n.id] = c.value
            return ast.Assign(targets=[self.target(t) for t in s.targets], value=v)
        if isinstance(s, ast.AugAssign):
            return ast.AugAssign(target=self.target(s.target), op=s.op, value=self.expr(s.value))
        if isinstance(s, ast.AnnAssign):
            if s.value is None:
                return None
            return ast.Assign(targets=[self.target(s.target)], value=self.expr(s.value))
        if isinstance(s, ast.Expr):
            if isinstance(s.value, ast.Constant):
                return None
            return ast.Expr(value=self.expr(s.value))
        if isinstance(s, ast.If):
            return ast.If(test=self.expr(s.test), body=self.stmts(s.body) or [ast.Pass()], orelse=self.stmts(s.orelse))
        if isinstance(s, ast.For):
            it = s.iter
            if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                    and it.func.id not in self.locals and not it.keywords):
                self.no("a loop over something other than range(...)")
            if not isinstance(s.target, ast.Name):
                self.no("a loop target that is not a name")
            if s.orelse:
                self.no("a for ... else")
            bounds = [_fold(self.expr(x)) for x in it.args]
            v = s.target.id
            if (all(isinstance(b, ast.Constant) and isinstance(b.value, int) for b in bounds) and len(bounds) <= 2
                    and not _assigns(s.body, v) and not _breaks(s.body)):
                lo, hi = (0, bounds[0].value) if len(bounds) == 1 else (bounds[0].value, bounds[1].value)
                if 0 <= hi - lo <= UNROLL:                # unrolled: the index is a constant in each copy
                    out = []
                    for c in range(lo, hi):
                        self.consts[v] = c
                        out.extend(self.stmts(s.body))
                    del self.consts[v]
                    if hi > lo:                           # after the loop the index holds its last value
                        out.append(ast.Assign(targets=[_name(v, ast.Store())], value=_const(hi - 1)))
                    return out
            self.loop_depth += 1
            body = self.stmts(s.body)
            self.loop_depth -= 1
            return ast.For(target=s.target, iter=ast.Call(func=_name("range"), args=bounds,
                                                          keywords=[]), body=body or [ast.Pass()], orelse=[])
        if isinstance(s, ast.While):
            self.no("a while loop (a data-dependent loop)")
        if isinstance(s, ast.Return):
            if self.slot:
                if s.value is not None and not (isinstance(s.value, ast.Constant) and s.value.value is None):
                    self.no("a slot that returns a value")
                return ast.Return(value=None)
            return ast.Return(value=None if s.value is None else self.expr(s.value))
        if isinstance(s, (ast.Pass, ast.Break, ast.Continue)):
            if isinstance(s, (ast.Break, ast.Continue)) and not self.loop_depth:
                self.no("break/continue outside a loop")
            return s
        self.no(f"a {type(s).__name__} statement")

    def target(self, t):
        if isinstance(t, ast.Name):
            if self.binds.get(t.id, PLAIN).kind != "plain":
                self.no(f"assigns to the argument {t.id}")
            return t
        if isinstance(t, ast.Tuple):
            return ast.Tuple(elts=[self.target(e) for e in t.elts], ctx=ast.Store())
        if isinstance(t, ast.Subscript):
            b = self.binding_of(t.value)
            if b is not None and b.kind == "lane":
                return self.lane_index(t, ast.Store())
            if b is not None and b.kind in ("rec", "field"):
                self.no("writes to a parameter")
            return ast.Subscript(value=self.expr(t.value), slice=self.expr(t.slice), ctx=ast.Store())
        self.no(f"an assignment to a {type(t).__name__}")

    # ---------------------------------------------------------------- expressions
    def binding_of(self, e) -> B | None:
        """The binding an expression denotes (lane array, record, field) or None for a plain value."""
        if isinstance(e, ast.Name):
            b = self.binds.get(e.id)
            return b if b is not None and b.kind != "plain" else None
        if isinstance(e, ast.Attribute):
            b = self.binding_of(e.value)
            if b is None or b.kind != "rec":
                return None
            lay = self.gen.layouts[b.root]
            p = b.path + (e.attr,)
            if p in lay.records:
                return B("rec", b.root, p)
            leaf = lay.leaves.get(p)
            if leaf is None:
                self.no(f"reads the field {'.'.join(p)}, which the record does not have")
            return B("field", b.root, p)
        return None

    def flat(self, row):
        """row * width + _rc_j: the flat index of lane _rc_j in row ``row``."""
        return ast.BinOp(left=_fold(ast.BinOp(left=row, op=ast.Mult(), right=_const(self.gen.width))), op=ast.Add(),
                         right=_name("_rc_j"))

    def leaf_load(self, b: B, flat):
        leaf = self.gen.layouts[b.root].leaves[b.path]
        off = _const(leaf.offset) if flat is None else _fold(ast.BinOp(left=_const(leaf.offset), op=ast.Add(),
                                                                       right=flat))
        return ast.Subscript(value=_name(f"_rc_{leaf.table}_{b.root}"), slice=self.flat(off), ctx=ast.Load())

    def lane_index(self, e: ast.Subscript, ctx):
        if isinstance(e.slice, (ast.Tuple, ast.Slice)):
            self.no("indexes a per-sample array with a tuple or a slice")
        return ast.Subscript(value=e.value, slice=self.flat(self.expr(e.slice)), ctx=ctx)

    def expr(self, e):
        b = self.binding_of(e)
        if b is not None:
            if b.kind == "field" and not self.gen.layouts[b.root].leaves[b.path].shape:
                return self.leaf_load(b, None)
            self.no(f"uses {ast.unparse(e)} as a whole (only its entries, its shape or as a call argument)")
        if isinstance(e, ast.Subscript):
            vb = self.binding_of(e.value)
            if vb is not None and vb.kind == "lane":
                return self.lane_index(e, ast.Load())
            if vb is not None and vb.kind == "field":
                return self.field_index(vb, e.slice)
            if isinstance(e.value, ast.Attribute) and e.value.attr == "shape":
                sb = self.binding_of(e.value.value)
                if sb is not None and sb.kind == "field":
                    shape = self.gen.layouts[sb.root].leaves[sb.path].shape
                    if not isinstance(e.slice, ast.Constant):
                        self.no("reads shape[...] with a non-constant index")
                    return _const(int(shape[e.slice.value]))
                if sb is not None and sb.kind == "lane":
                    if not (isinstance(e.slice, ast.Constant) and e.slice.value == 0):
                        self.no("reads shape[k > 0] of a per-sample vector")
                    return _const(sb.size)
            return ast.Subscript(value=self.expr(e.value), slice=self.expr(e.slice), ctx=ast.Load())
        if isinstance(e, ast.Attribute):
            if isinstance(e.value, ast.Name) and e.value.id not in self.locals:
                obj = self.global_value(e.value.id)
                if isinstance(obj, types.ModuleType):
                    return self.module_attr(obj, e.attr)
                return ast.Attribute(value=self.expr(e.value), attr=e.attr, ctx=ast.Load())
            if e.attr == "shape" and self.binding_of(e.value) is not None:
                b = self.binding_of(e.value)
                if b.kind == "field":
                    shape = self.gen.layouts[b.root].leaves[b.path].shape
                elif b.kind == "lane":
                    shape = (b.size,)
                else:
                    self.no(f"reads the shape of the record {ast.unparse(e.value)}")
                return ast.Tuple(elts=[_const(int(n)) for n in shape], ctx=ast.Load())
            return ast.Attribute(value=self.expr(e.value), attr=e.attr, ctx=ast.Load())
        if isinstance(e, ast.Name):
            if e.id in self.consts:
                return _const(self.consts[e.id])
            if e.id in self.locals:
                return e
            return self.global_name(e.id)
        if isinstance(e, ast.Call):
            return self.call(e)
        if isinstance(e, ast.BinOp) and isinstance(e.op, ast.Div):
            r = self.reciprocal(e.right)
            if r is not None:                   # x / p.m -> x * (1 / p.m), the reciprocal made once per block
                return ast.BinOp(left=self.expr(e.left), op=ast.Mult(), right=r)
        if isinstance(e, (ast.Lambda, ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp, ast.Await,
                          ast.Yield, ast.YieldFrom, ast.NamedExpr, ast.Starred, ast.JoinedStr)):
            self.no(f"a {type(e).__name__} expression")
        new = type(e)()
        for f, v in ast.iter_fields(e):
            if isinstance(v, ast.AST):
                setattr(new, f, self.expr(v) if isinstance(v, ast.expr) else v)
            elif isinstance(v, list):
                setattr(new, f, [self.expr(x) if isinstance(x, ast.expr) else x for x in v])
            else:
                setattr(new, f, v)
        return _fold(new)

    def reciprocal(self, e):
        """The load of 1 / e from the block's reciprocal rows when e is a scalar float field (or a
        conditional choice between such fields); else None."""
        if isinstance(e, ast.IfExp):
            a, c = self.reciprocal(e.body), self.reciprocal(e.orelse)
            if a is None or c is None:
                return None
            return ast.IfExp(test=self.expr(e.test), body=a, orelse=c)
        b = self.binding_of(e)
        if b is None or b.kind != "field":
            return None
        leaf = self.gen.layouts[b.root].leaves[b.path]
        if leaf.shape or leaf.table != "F":
            return None
        rows = self.gen.recips.setdefault(b.root, {})
        row = rows.setdefault(leaf.offset, len(rows))
        return ast.Subscript(value=_name(f"_rc_R_{b.root}"), slice=self.flat(_const(row)), ctx=ast.Load())

    def field_index(self, b: B, sl):
        shape = self.gen.layouts[b.root].leaves[b.path].shape
        idx = list(sl.elts) if isinstance(sl, ast.Tuple) else [sl]
        if any(isinstance(i, ast.Slice) for i in idx) or len(idx) != len(shape):
            self.no(f"indexes the field {'.'.join(b.path)} of shape {shape} with [{ast.unparse(sl)}]")
        flat = None
        for ax, i in enumerate(idx):
            term = self.expr(i)
            stride = int(np.prod(shape[ax + 1:])) if ax + 1 < len(shape) else 1
            if stride != 1:
                term = ast.BinOp(left=term, op=ast.Mult(), right=_const(stride))
            flat = term if flat is None else ast.BinOp(left=flat, op=ast.Add(), right=term)
        return self.leaf_load(b, flat)

    # -- globals
    def global_value(self, n):
        g = self.py.__globals__
        if n in g:
            return g[n]
        if hasattr(builtins, n):
            return getattr(builtins, n)
        self.no(f"reads the undefined name {n}")

    def invariant(self, e) -> bool:
        """Whether expression ``e`` has one value for a whole run: numbers, numeric module globals and module
        constants (``math.pi``), the period ``Ts``, parameter values, a helper's argument that was such a value,
        locals assigned only such values, and arithmetic and math calls of them. LLVM may fold such a call of
        cos or sin when it compiles, or compute it once before the time loop: either way before the flag that
        the small and fast forms raise beyond their range can be read."""
        if isinstance(e, ast.Constant):
            return isinstance(e.value, (int, float)) and not isinstance(e.value, bool)
        if isinstance(e, ast.Name):
            n = e.id
            if n in self.binds and n not in self.stores:
                return self._invariant_binding(n)
            if n in self.stores:
                return self._invariant_local(n)
            v = self.py.__globals__.get(n)
            return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
        b = self.binding_of(e)
        if b is not None:
            return b.kind == "field" and not self.gen.layouts[b.root].leaves[b.path].shape
        if isinstance(e, ast.Attribute) and isinstance(e.value, ast.Name) and e.value.id not in self.locals:
            mod = self.py.__globals__.get(e.value.id)
            return isinstance(mod, types.ModuleType) and isinstance(getattr(mod, e.attr, None), float)
        if isinstance(e, ast.Subscript):
            vb = self.binding_of(e.value)
            if vb is None and isinstance(e.value, ast.Name) and e.value.id not in self.locals:
                g = self.py.__globals__.get(e.value.id)          # a module-level table of numbers: TAB[1]
                return _numbers(g) and self.invariant(e.slice)
            return vb is not None and vb.kind == "field" and self.invariant(e.slice)
        if isinstance(e, ast.UnaryOp):
            return self.invariant(e.operand)
        if isinstance(e, ast.BinOp):
            return self.invariant(e.left) and self.invariant(e.right)
        if isinstance(e, ast.Call) and isinstance(e.func, ast.Attribute) and isinstance(e.func.value, ast.Name):
            mod = self.py.__globals__.get(e.func.value.id)
            return mod in (math, np) and e.func.value.id not in self.locals and all(map(self.invariant, e.args))
        return False

    def _invariant_binding(self, n) -> bool:
        """Parameter ``n`` holds a value :meth:`invariant` takes (``Ts``, such a helper argument, a parameter field)."""
        return self.binds[n] == INVARIANT or self.binds[n].kind == "field"

    @functools.cached_property
    def _plain_assigns(self) -> dict:
        """name -> the values of its plain assignments ``name = value`` in the function (walked once)."""
        out: dict = {}
        for node in ast.walk(self.tree):
            if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
                out.setdefault(node.targets[0].id, []).append(node.value)
        return out

    def _only_alias(self, n, b) -> bool:
        """Whether every assignment of local ``n`` in the function is ``n = <the parameter b>`` (so ``n`` can be an
        alias of it); ``g = 0.0`` then ``if c: g = p.k`` is a local that holds one value or the other."""
        values = self._plain_assigns.get(n, [])
        return len(values) == self.stores.get(n, 0) and all(self.binding_of(v) == b for v in values)

    @functools.cached_property
    def _loop_bounds(self) -> dict:
        """name -> the argument lists of the ``for name in range(...)`` loops over it in the function (walked once)."""
        out: dict = {}
        for node in ast.walk(self.tree):
            if isinstance(node, ast.For) and isinstance(node.target, ast.Name):
                it = node.iter
                ok = isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                out.setdefault(node.target.id, []).append(it.args if ok else None)
        return out

    def _invariant_local(self, n) -> bool:
        """A local assigned only plainly (``n = ...``) from values :meth:`invariant` takes, or the index of loops
        over ``range`` of such values (unrolled, or unrolled by LLVM, each copy's index is a constant)."""
        if n in self._visiting or (n in self.binds and not self._invariant_binding(n)):
            return False
        values = self._plain_assigns.get(n, [])
        loops = self._loop_bounds.get(n, [])
        if len(values) + len(loops) != self.stores.get(n, 0) or None in loops:   # an augmented or tuple assignment
            return False
        self._visiting.add(n)
        try:
            return all(self.invariant(v) for v in values) and all(self.invariant(a) for args in loops for a in args)
        finally:
            self._visiting.discard(n)

    def global_name(self, n):
        obj = self.global_value(n)
        if getattr(builtins, n, None) is obj:
            return _name(n)
        if isinstance(obj, types.ModuleType):
            self.no(f"uses the module {n} as a value")
        if python_function(obj)[0] is not None:
            self.no(f"uses the function {n} as a value")
        return _name(self.gen.alias(obj, n))

    def module_attr(self, mod, attr):
        if (mod, attr) in _VMATH:
            self.trig |= _VMATH[(mod, attr)] in _SMALL
            return _name(self.gen.vname(_VMATH[(mod, attr)]))
        obj = getattr(mod, attr, None)
        if python_function(obj)[0] is not None:
            self.no(f"uses the function {mod.__name__}.{attr} as a value")
        return ast.Attribute(value=_name(self.gen.alias(mod, mod.__name__.split(".")[0])), attr=attr, ctx=ast.Load())

    def callee(self, f):
        """(object, expression) of a call's function."""
        if isinstance(f, ast.Name) and f.id not in self.locals:
            obj = self.global_value(f.id)
            return obj, None
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id not in self.locals:
            mod = self.global_value(f.value.id)
            if isinstance(mod, types.ModuleType):
                return getattr(mod, f.attr, None), (mod, f.attr)
        self.no(f"calls {ast.unparse(f)}, which is not a module-level function")

    def call(self, e: ast.Call):
        obj, modattr = self.callee(e.func)
        if e.keywords:
            self.no(f"calls {ast.unparse(e.func)} with keyword arguments")
        py, _ = python_function(obj)
        if py is not None:                              # a user function: rewrite it for these bindings
            binds, args = [], []
            try:
                stores = _stores(py)
            except (OSError, TypeError):
                stores = None                           # no source: _function says so
            params = py.__code__.co_varnames[:py.__code__.co_argcount]
            for i, a in enumerate(e.args):
                b = self.binding_of(a)
                if (b is not None and b.kind == "field" and not self.gen.layouts[b.root].leaves[b.path].shape
                        and (stores is None or i >= len(params) or params[i] in stores)):
                    b = None                            # a scalar field the callee reassigns: a plain value
                if b is None:
                    binds.append(INVARIANT if self.invariant(a) else PLAIN)
                    args.append(_unliteral(self.expr(a)))
                else:
                    binds.append(b)
                    if b.kind == "lane":
                        args.append(a)
            name = self.gen._function(py, binds)
            self.allocates |= self.gen.allocates.get(name, True)
            self.trig |= self.gen.trig.get(name, False)
            roots = sorted({b.root for b in binds if b.kind in ("rec", "field")})
            args += [_name(t) for r in roots for t in self.gen.tables(r)] + [_name("_rc_j")]
            return ast.Call(func=_name(name), args=args, keywords=[])
        for a in e.args:
            b = self.binding_of(a)
            if b is not None and not (b.kind == "field" and not self.gen.layouts[b.root].leaves[b.path].shape):
                self.no(f"passes {ast.unparse(a)} whole to {ast.unparse(e.func)}")
        mod = getattr(obj, "__module__", None) or (modattr[0].__name__ if modattr else "")
        if isinstance(obj, np.ufunc) or type(obj).__module__.split(".")[0] == "numpy":
            mod = "numpy"
        if modattr is not None and modattr in _VMATH and (len(e.args) != 1 or e.keywords):
            self.no(f"calls {ast.unparse(e.func)} with {len(e.args)} arguments{' and keywords' if e.keywords else ''} "
                    f"(its lane form takes one)")
        if modattr is not None and modattr in _VMATH and all(self.invariant(a) for a in e.args):
            # one value for the run: the safe form, whose range test is a branch, not a flag (see invariant:
            # cos(4.0) or cos(OMEGA * Ts) in a small form would be a silent NaN on the numba build)
            func = _name(_VMATH[modattr] + "_safe")
        elif modattr is not None and modattr in _VMATH:
            self.trig |= _VMATH[modattr] in _SMALL
            func = _name(self.gen.vname(_VMATH[modattr]))
        elif modattr is not None:
            if modattr[0].__name__.split(".")[0] not in _LIBRARY_OK:
                self.no(f"calls {ast.unparse(e.func)}")
            self.allocates |= modattr[0] is not math
            func = self.module_attr(*modattr)
        elif isinstance(e.func, ast.Name) and getattr(builtins, e.func.id, None) is obj:
            func = _name(e.func.id)
        elif (mod or "").split(".")[0] in _LIBRARY_OK:
            self.allocates |= mod.split(".")[0] != "math"
            func = self.global_name(e.func.id)
        else:
            self.no(f"calls {ast.unparse(e.func)} ({type(obj).__name__})")
        return ast.Call(func=func, args=[self.expr(a) for a in e.args], keywords=[])


def _unliteral(e: ast.expr) -> ast.expr:
    """An integer constant passed to a user function as ``np.int64(c)``: numba types a bare constant as a
    literal and compiles the callee once per value (a helper called with j = 0 .. 3 of an unrolled loop:
    four type inferences); ``np.int64(c)`` is an int64 that LLVM folds the same after inlining (a cast,
    where ``int(c)`` would compile numba's ``int`` overload in every new process)."""
    if isinstance(e, ast.Constant) and type(e.value) is int:
        return ast.Call(func=ast.Attribute(value=_name("np"), attr="int64", ctx=ast.Load()), args=[e], keywords=[])
    return e


def _shapes(n: dict) -> dict:
    """Per slot, the rows of each argument (0: not a per-sample vector), from the sizes nx, nu, nz, nd and the
    slot table :data:`~robustctl.engine.footprint.ARGS` (the blocked template measures the full state: ny = nx)."""
    n = {**n, "ny": n["nx"]}
    return {slot: tuple(n[size] if role == "lane" else 0 for (_, size), role in zip(ARGS[slot], roles))
            for slot, roles in ROLES.items()}


def generate(slots: dict, layouts: dict, sizes: dict, width: int, variant: str = "fast",
             small: tuple = ()) -> tuple[str, dict, dict, tuple]:
    """(source, globals, reciprocals, small slots) of the lane functions ``lane_<slot>`` of ``slots``
    ({slot: function}), and of ``small_<slot>`` for those of the slots ``small`` whose code calls sin
    or cos (the fourth item: the *small* variant, the same function with
    :func:`~robustctl.engine.vmath.vcos_small` and :func:`~robustctl.engine.vmath.vsin_small`; the
    helpers it calls that take no sine or cosine, directly or below, are the fast variant's own).

    ``reciprocals``: per record root, the float-table offsets of the scalar fields the code divides
    by, in the order of their rows in ``_rc_R_<root>`` (which the generated loop fills with 1 / field
    once per block: ``x / p.m`` becomes ``x * _rc_R_p[...]``).

    ``variant``: "small" (cos/sin for angles within +-3 rad), "fast" (vectorised cos/sin with the full
    reduction; both flag an argument beyond their range) or "safe" (the same arithmetic, the C library
    beyond the range); ``layouts`` maps a
    record root (``p``, ``c``, ``q``, ``a``) to its :class:`Layout`; ``sizes`` gives nx, nu, nz, nr, nd
    (the rows of each per-sample vector, constants in the generated code); ``width`` the lanes of a
    block (every array argument is flat: rows of ``width`` lanes).
    Raises :class:`Unsupported`."""
    shapes = _shapes(sizes)
    gen = _Gen(layouts, variant, width)
    for slot, fn in slots.items():
        if slot in ROLES:
            gen.slot(slot, fn, shapes[slot])
    funcs, smalls = list(gen.funcs), []
    for i, slot in enumerate(small):
        if slot in slots:
            sg = _Gen(layouts, "small", width, share=gen, tag=f"m{i}_")
            if sg.trig[sg.slot(slot, slots[slot], shapes[slot], prefix="small")]:   # else the one function serves
                funcs += sg.funcs
                smalls.append(slot)
    return ("\n".join(funcs), gen.globals, {r: sorted(rows, key=rows.get) for r, rows in gen.recips.items()},
            tuple(smalls))


def allocating(slots: dict, layouts: dict, sizes: dict, width: int) -> frozenset:
    """The slots (of ``slots``) whose lane function makes arrays (it, or a function it calls)."""
    gen = _Gen(layouts, "fast", width)
    shapes = _shapes(sizes)
    out = set()
    for slot, fn in slots.items():
        if slot in ROLES and gen.allocates.get(gen.slot(slot, fn, shapes[slot]), True):
            out.add(slot)
    return frozenset(out)
