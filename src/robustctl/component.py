"""The contract every model block shares: parameters declared once, functions by identity.

A component (plant, controller, reference, disturbance, actuator) is a frozen dataclass whose
*compiled parameters* are its annotated fields:

=====================  ==========================================  ===========================
annotation             value                                       read in compiled code as
=====================  ==========================================  ===========================
``float``              a real number                               ``p.name``
``int``, ``bool``      an integer / a flag                         ``p.name``
an ``IntEnum``         a member, its name (``"sat"``) or value     ``p.name == Switching.SAT``
``Vec[4]``             4 numbers (a scalar is broadcast)           ``p.name[j]``
``Vec["n"]``           ``self.n`` numbers (``n`` any attribute)    ``p.name[j]``
``Mat[2, "nx"]``       a 2 x ``self.nx`` matrix                    ``p.name[i, j]``
a :class:`Params`      a nested declared dataclass                 ``p.name.field``
=====================  ==========================================  ===========================

Fields with any other annotation (``str``, ``tuple | None``, ...) are configuration only and are
not compiled; a quantity computed from the fields for the compiled code is a :class:`derived`
property (``@derived def Binv(self): return np.linalg.inv(self.B)``), never a stored copy.

From this declaration the library derives the record layout (a NumPy structured dtype, the
same layout as the C ``struct`` of :mod:`robustctl.codegen`), :meth:`Declared.pack`, shape
checks at construction, and :meth:`Declared.describe`. The compiled functions receive the
parameters as one record ``p`` and read them by name.

A component's numerical behaviour is one function per *slot* of its kind (``deriv`` for a
plant, ``init``/``step`` for a controller, ...), given as a class attribute: a plain Python
function, a ``staticmethod`` or a numba function. The engine takes the function object itself
(never a name to import) and compiles it, with every function it calls, for the kernel. Every
quantity that changes in time is passed in and returned (written to an output array); nothing
is stored on ``self`` after construction.
"""
from __future__ import annotations

import enum
import sys
from dataclasses import dataclass, fields, is_dataclass
from typing import ClassVar

import numpy as np

from ._validate import choice, declared_bool, declared_float, declared_int, fail, numeric_entries

# ------------------------------------------------------------------ declarations


@dataclass(frozen=True)
class Shape:
    """A declared array shape: entries are ints, attribute names (``"n"``) or ``None`` (any)."""

    dims: tuple

    def resolve(self, owner, value: np.ndarray) -> tuple:
        want = []
        for ax, d in enumerate(self.dims):
            if d is None:
                want.append(value.shape[ax] if ax < value.ndim else None)
            elif isinstance(d, str):
                want.append(int(getattr(owner, d)))
            else:
                want.append(int(d))
        return tuple(want)

    def __repr__(self):
        kind = "Vec" if len(self.dims) == 1 else "Mat"
        return f"{kind}[{', '.join(repr(d) for d in self.dims)}]"


class Vec:
    """Annotation of a vector parameter: ``Vec[4]``, ``Vec["n"]`` (length ``self.n``) or ``Vec[None]``."""

    def __class_getitem__(cls, n):
        return Shape((n,))


class Mat:
    """Annotation of a matrix parameter: ``Mat[2, 3]``, ``Mat["n", "n"]``, ``Mat[None, "nx"]``."""

    def __class_getitem__(cls, mn):
        if not isinstance(mn, tuple) or len(mn) != 2:
            raise TypeError("Mat takes two dimensions: Mat[rows, cols]")
        return Shape(tuple(mn))


class derived(property):
    """A compiled parameter computed from the fields (e.g. an inverse of a nominal matrix).

    Use like ``property``; its value (a number or an array) becomes a record field of the same name.
    """


def enum_value(enum_cls: type[enum.IntEnum], field: str, value) -> enum.IntEnum:
    """``value`` (member, name in any case with ``-`` for ``_``, or integer value) as a member of ``enum_cls``."""
    if isinstance(value, enum_cls):
        return value
    if isinstance(value, str):
        names = {m.name.lower().replace("_", "-"): m for m in enum_cls}
        key = value.strip().lower().replace("_", "-")
        return names[choice(field, key, list(names))]
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        try:
            return enum_cls(int(value))
        except ValueError:
            pass
    valid = ", ".join(m.name.lower().replace("_", "-") for m in enum_cls)
    fail(field, value, f"is not a {enum_cls.__name__}", f"give one of {valid}")


def _annotation(cls, f):
    t = f.type
    if isinstance(t, str):
        # evaluate in the module of the class that declares the field, not of a subclass that inherits it
        owner = next((k for k in cls.__mro__ if f.name in vars(k).get("__annotations__", {})), cls)
        mod = sys.modules.get(owner.__module__)
        ns = dict(vars(mod)) if mod is not None else {}
        ns.update({"Vec": Vec, "Mat": Mat})
        try:
            t = eval(t, ns, dict(vars(owner)))
        except Exception:               # an annotation we cannot evaluate is configuration only
            return None
    return t


def _kind(t):
    """('scalar', dtype) / ('enum', cls) / ('array', Shape) / ('nested', cls), or None (not compiled)."""
    if t is float:
        return ("scalar", np.float64)
    if t is bool:
        return ("scalar", np.bool_)
    if t is int:
        return ("scalar", np.int64)
    if isinstance(t, type) and issubclass(t, enum.IntEnum):
        return ("enum", t)
    if isinstance(t, Shape):
        return ("array", t)
    if isinstance(t, type) and issubclass(t, Declared):
        return ("nested", t)
    return None


def declared_fields(cls) -> tuple[tuple[str, tuple], ...]:
    """(name, kind) of every compiled field of ``cls``, in declaration order (cached per class)."""
    got = cls.__dict__.get("_rc_fields")
    if got is None:
        out = []
        for f in fields(cls):
            if f.name.startswith("_"):
                continue
            k = _kind(_annotation(cls, f))
            if k is not None:
                out.append((f.name, k))
        got = tuple(out)
        setattr(cls, "_rc_fields", got)
    return got


def derived_names(cls) -> tuple[str, ...]:
    got = cls.__dict__.get("_rc_derived")
    if got is None:
        seen, out = set(), []
        for klass in cls.__mro__:
            for name, v in vars(klass).items():
                if isinstance(v, derived) and name not in seen:
                    seen.add(name)
                    out.append(name)
        got = tuple(out)
        setattr(cls, "_rc_derived", got)
    return got


def _array_value(owner, name: str, shape: Shape, value, *, entries: bool = True) -> np.ndarray:
    if entries:                                 # checked once, at construction
        numeric_entries(name, value, f"{type(owner).__name__} declares `{name}: {shape!r}`")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        fail(name, value, "is not numeric", "give a number or an array of numbers")
    want = shape.resolve(owner, arr)
    if (arr.ndim == 0 or (arr.ndim == 1 and arr.size == 1 and len(want) == 1)) and None not in want:
        arr = np.full(want, float(arr.reshape(-1)[0]))
    if arr.ndim == 1 and len(want) == 2 and arr.size == 0:
        arr = arr.reshape(want[0] if want[0] is not None else 0, -1 if want[1] is None else want[1])
    if arr.ndim != len(want) or any(w is not None and w != s for w, s in zip(want, arr.shape)):
        where = ", ".join(f"{d} = {w}" if isinstance(d, str) else str(w)
                          for d, w in zip(shape.dims, want) if w is not None)
        fail(name, value, f"has shape {arr.shape}, {type(owner).__name__} expects {shape!r} ({where})",
             f"give an array of shape {tuple('any' if w is None else w for w in want)}")
    return arr


class Declared:
    """Base of declared parameter sets (:class:`Params`) and components (:class:`Component`).

    Subclasses are frozen dataclasses. On construction every compiled field is converted (an
    enumeration from its name) and its shape checked against the declaration, before the
    subclass's own ``__post_init__`` checks run. Values are never coerced: an ``int`` field takes
    an integer or an exactly whole float (3.0 becomes 3; 2.7 is refused), a ``bool`` field only
    True or False, a ``float`` field any real number but NaN (an int is kept; +-inf means "no
    limit"), an array field numbers only (no string, boolean or NaN entry).
    """

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if "__repr__" not in cls.__dict__:      # keep Declared.__repr__: @dataclass adds a repr only where none is
            cls.__repr__ = Declared.__repr__
        own = cls.__dict__.get("__post_init__")
        if own is not None and not getattr(own, "_rc_wrapped", False):
            def __post_init__(self, _own=own):
                Declared._rc_prepare(self)
                _own(self)
            __post_init__._rc_wrapped = True
            cls.__post_init__ = __post_init__

    def __post_init__(self):
        Declared._rc_prepare(self)

    __post_init__._rc_wrapped = True

    @staticmethod
    def _rc_prepare(self):
        if self.__dict__.get("_rc_prepared"):
            return
        for name, (kind, arg) in declared_fields(type(self)):
            v = getattr(self, name)
            if kind == "enum":
                object.__setattr__(self, name, enum_value(arg, name, v))
            elif kind == "nested" and not isinstance(v, arg):
                fail(name, v, f"is not a {arg.__name__}", f"give a {arg.__name__}(...)")
            elif kind == "scalar":                      # exact values only: never truncated or cast
                owner = type(self).__name__
                if type(v) is float and arg is np.float64 and v == v:
                    continue                            # the common case
                if arg is np.int64:
                    w = declared_int(name, v, owner)
                    if not isinstance(v, (int, np.integer)):
                        object.__setattr__(self, name, w)       # 3.0 -> 3, as packed and described
                elif arg is np.bool_:
                    declared_bool(name, v, owner)
                else:
                    declared_float(name, v, owner)
        object.__setattr__(self, "_rc_prepared", True)
        for name, (kind, arg) in declared_fields(type(self)):
            if kind == "array":
                _array_value(self, name, arg, getattr(self, name))

    def __getstate__(self):
        # compiled entry points are per process: never pickled (Dask workers, multiprocessing)
        return {k: v for k, v in self.__dict__.items() if k != "_rc_ready"}

    # ---- layout ----
    def _values(self) -> list[tuple[str, object]]:
        out = []
        for name, (kind, arg) in declared_fields(type(self)):
            v = getattr(self, name)
            if kind == "array":
                out.append((name, _array_value(self, name, arg, v, entries=False)))
            elif kind == "enum":
                out.append((name, np.int64(int(v))))
            elif kind == "nested":
                out.append((name, v.pack()[0]))
            else:
                out.append((name, arg(v)))
        for name in derived_names(type(self)):
            out.append((name, getattr(self, name)))
        return out

    @staticmethod
    def _dtype_of(name, v):
        if isinstance(v, np.void):
            return (name, v.dtype)
        if isinstance(v, (bool, np.bool_)):
            return (name, np.bool_)
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            return (name, np.int64)
        a = np.asarray(v, dtype=float)
        return (name, np.float64, a.shape) if a.ndim else (name, np.float64)

    def pack(self) -> np.ndarray:
        """The compiled parameters as a one-element structured array (its dtype is :meth:`record_dtype`)."""
        got = self.__dict__.get("_rc_packed")
        if got is None:
            vals = self._values()
            if not vals:
                vals = [("_", 0.0)]         # numba needs at least one field
            dt = np.dtype([self._dtype_of(n, v) for n, v in vals], align=True)
            got = np.zeros(1, dtype=dt)
            for n, v in vals:
                got[n][0] = v
            got.flags.writeable = False
            object.__setattr__(self, "_rc_packed", got)
        return got

    def record_dtype(self) -> np.dtype:
        """The record layout: one named field per compiled parameter (nested for :class:`Params`)."""
        return self.pack().dtype

    def describe(self) -> dict:
        """Every field and its value, for summaries (JSON-ready)."""
        out = {"type": type(self).__name__}
        for f in fields(self):
            if f.name.startswith("_"):
                continue
            out[f.name] = _jsonable(getattr(self, f.name))
        return out

    def __repr__(self) -> str:
        """``Name(field=value, ...)`` of the fields that differ from their defaults; numbers in 6 digits, an
        array of more than 6 numbers as its shape and range (``<4x4 -12.3 .. 5.6>``)."""
        from dataclasses import MISSING

        def brief(v):
            if isinstance(v, enum.Enum):
                return f"{type(v).__name__}.{v.name}"
            if isinstance(v, (Declared, str, bool, type(None))) or callable(v):
                return repr(v)
            try:
                a = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                return repr(v)
            if a.ndim == 0:
                return f"{a.item():.6g}"
            if a.size > 6:
                return f"<{'x'.join(map(str, a.shape))} {np.nanmin(a):.3g} .. {np.nanmax(a):.3g}>"
            body = lambda r: ", ".join(brief(e) for e in r) + ("," if len(r) == 1 else "")   # noqa: E731
            return "(" + body(a) + ")" if a.ndim == 1 else "(" + ", ".join(f"({body(r)})" for r in a) + ",)" * (
                len(a) == 1) + ")" * (len(a) != 1)

        def same(v, d):
            if v is d or v is None or d is None:
                return v is d
            try:
                return bool(np.array_equal(np.asarray(v, dtype=float), np.asarray(d, dtype=float), equal_nan=True))
            except (TypeError, ValueError):
                try:
                    return bool(v == d)
                except Exception:               # a comparison that is not a truth value: differs
                    return False

        parts = []
        for f in fields(self):
            if f.name.startswith("_") or not f.repr:
                continue
            v = getattr(self, f.name)
            d = f.default if f.default is not MISSING else (
                f.default_factory() if f.default_factory is not MISSING else MISSING)
            if d is MISSING or not same(v, d):
                parts.append(f"{f.name}={brief(v)}")
        return f"{type(self).__name__}({', '.join(parts)})"


def _jsonable(v):
    if isinstance(v, Declared):
        return v.describe()
    if isinstance(v, enum.Enum):
        return v.name.lower().replace("_", "-")
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, tuple):
        return [_jsonable(e) for e in v]
    if is_dataclass(v) and not isinstance(v, type):
        return {f.name: _jsonable(getattr(v, f.name)) for f in fields(v)}
    return v


@dataclass(frozen=True)
class Params(Declared):
    """A declared parameter set with no functions of its own (e.g. a nominal model shared by a
    plant and its laws); nested in a component it is read as ``p.field.sub``."""


@dataclass(frozen=True)
class Component(Declared):
    """Base of every declared component (plant, controller, reference, disturbance, actuator, estimator).

    A frozen dataclass whose annotated fields are its parameters (checked once, at construction)
    and whose function slots, named by the class attribute ``slots`` of each base class, hold its
    physics or its law. The engine reads the parameters by name in compiled code from the record
    ``pack()`` builds; :meth:`slot_function` gives the function in a slot, :meth:`compiled` the slots
    compiled for calls from Python. docs/components.md is the guide.
    """

    #: the function slots of this kind of component (set by each base class)
    slots: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def slot_function(cls, slot: str):
        """The function object in ``slot`` (plain function, staticmethod or numba function)."""
        for klass in cls.__mro__:
            if slot in vars(klass):
                fn = vars(klass)[slot]
                if isinstance(fn, staticmethod):
                    fn = fn.__func__
                return fn
        from .errors import DeclarationError
        from .engine.contract import SIGNATURES
        sig = SIGNATURES.get(slot, f"{slot}(...)")
        raise DeclarationError(f"{cls.__name__} has no `{slot}` function. Fix: define `def {sig}` in its module "
                               f"and set `{slot} = staticmethod({slot})` in the class body.")

    @classmethod
    def slot_functions(cls) -> dict:
        return {s: cls.slot_function(s) for s in cls.slots}

    def compiled(self):
        """This component's slots compiled for calls from Python (see :mod:`robustctl.engine.kernels`)."""
        from .engine.kernels import component_calls
        return component_calls(type(self))

    def _entry(self, fn: str, *args):
        """The compiled entry ``fn`` of :mod:`robustctl.engine.calls` for these argument types (float64
        vectors and this component's record), looked up once per instance."""
        ready = self.__dict__.get("_rc_ready")
        if ready is None:
            ready = {}
            object.__setattr__(self, "_rc_ready", ready)
        f = ready.get(fn)
        if f is None:
            f = ready[fn] = self.compiled().prepare(fn, *args)
        return f

    def _call(self, fn: str, *args):
        return self._entry(fn, *args)(*args)


def unbound_slot(*args):
    raise RuntimeError("a kernel slot was called before the builder bound a component function to it")


def evaluate_over_time(call, P: np.ndarray, t, n: int, *extra) -> np.ndarray:
    """Call ``call(t, *extra, P, out)`` at one time or each of an array of times.

    Returns shape (n,) for a scalar ``t``, else (len(t), n). Used by the Python-side
    ``__call__`` of references and disturbances (the engine calls the slots directly).
    """
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty((ts.size, n))
    for i, ti in enumerate(ts):
        call(float(ti), *extra, P, out[i])
    return out[0] if np.ndim(t) == 0 else out


__all__ = ["Component", "Declared", "Params", "Vec", "Mat", "Shape", "derived", "enum_value",
           "declared_fields", "evaluate_over_time"]
