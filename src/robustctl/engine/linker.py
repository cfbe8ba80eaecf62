"""Compile component functions by identity, with a key that covers everything they call.

:class:`Linker` takes the function objects of a kernel's slots (plain Python functions or numba
functions, from any module, ``__main__``, a notebook cell or a closure) and makes a fresh numba
function of each, and of every function they call, transitively, across modules. The fresh copies
call each other, never a pre-compiled dispatcher whose own on-disk cache could be stale (numba's
cache of a function does not notice that a callee in another file changed). While linking it
hashes what determines the machine code: each function's bytecode, constants and names, its
numba options, the values of the module globals it reads at compile time (numbers, arrays,
enumerations, tuples), the closure cells, and the versions of Python, NumPy, numba and llvmlite.
Equal keys mean equal code; an edit anywhere in the closure gives a new key.

Once the key is known, :meth:`Linker.name_for` renames every fresh copy to ``<qualname>__k<key>``
before anything compiles. numba names a compiled function by module, qualname and a per-process
counter, so the same law compiled into two kernels in two processes can get the same symbol with
different bodies; a process that then loads both from the cache would call whichever body LLVM
linked first (numba issue 10486). With the kernel's key in every name, equal symbols mean equal code.

The engine's own functions (``ENGINE_MODULES``) are the exception: a kernel's linker hands them to the
engine's linker (:func:`robustctl.engine.kernels.engine_linker`), which makes one fresh copy of each per
process, named ``<qualname>__e<engine key>`` (a key of those modules' sources), shared by every kernel
and cached on disk on its own; the kernel's key covers the engine key.
"""
from __future__ import annotations

import collections
import dis
import enum
import functools
import hashlib
import inspect
import linecache
import os
import platform
import sys
import textwrap
import types

import llvmlite
import numba
import numpy as np
from numba.core.dispatcher import Dispatcher

from ..errors import RobustCtlError

#: top-level packages whose functions numba implements itself; they are never relinked
_LIBRARY_ROOTS = frozenset({"numpy", "numba", "math", "cmath", "builtins", "scipy", "llvmlite", "operator",
                            "random", "_operator"})
_KEPT_OPTIONS = ("inline", "forceinline", "_nrt", "fastmath", "error_model", "boundscheck", "nogil", "parallel")


class KernelBuildError(RobustCtlError, TypeError):
    """A component function that the engine cannot compile (the message names component, function and fix)."""


def _is_library(obj) -> bool:
    mod = getattr(obj, "__module__", None) or ""
    return mod.split(".")[0] in _LIBRARY_ROOTS


def python_function(obj):
    """(plain function, numba options) of a function-like object, or (None, None)."""
    if isinstance(obj, staticmethod):
        obj = obj.__func__
    if isinstance(obj, Dispatcher):
        return obj.py_func, {k: v for k, v in obj.targetoptions.items() if k in _KEPT_OPTIONS}
    if isinstance(obj, types.FunctionType) and not _is_library(obj):
        return obj, {}
    return None, None


def _same_code(a, b) -> bool:
    """Whether code objects ``a`` and ``b`` hold the same instructions, names and constants (nested code
    objects compared the same way)."""
    if a.co_code != b.co_code or a.co_names != b.co_names or a.co_varnames != b.co_varnames \
            or a.co_freevars != b.co_freevars or len(a.co_consts) != len(b.co_consts):
        return False
    return all(_same_const(x, y) for x, y in zip(a.co_consts, b.co_consts))


def _same_const(x, y) -> bool:
    """Constants of two code objects alike: floats by their digits (-0.0 is not 0.0, nan is nan), tuples entry by
    entry, code objects by :func:`_same_code`, anything else (a frozenset, whose order a .pyc may change) by ==."""
    if type(x) is not type(y):
        return False
    if isinstance(x, types.CodeType):
        return _same_code(x, y)
    if isinstance(x, (float, complex)):
        return repr(x) == repr(y)
    if isinstance(x, tuple):
        return len(x) == len(y) and all(_same_const(p, q) for p, q in zip(x, y))
    return x == y


@functools.lru_cache(maxsize=64)
def _compiled(filename: str, text: str):
    """The module code of the file ``filename`` holding ``text`` (None if it does not compile)."""
    try:
        return compile(text, filename, "exec", dont_inherit=True)
    except (SyntaxError, ValueError):
        return None


@functools.lru_cache(maxsize=None)
def source_of(py) -> str:
    """The dedented source of the function ``py``, checked against the code this process runs.

    :func:`inspect.getsource` reads the function's file (or notebook cell) as it is now; where it changed after
    ``py`` was defined (an edit saved without importing the module or running the cell again) that text is not
    ``py``. Every translator of component source (the C generator, the lane transform, the size analysis)
    reads it here, so none translates code the process does not run: the file's text is compiled again (whole:
    CPython compiles a call ``m.f(x)`` differently where ``m`` is an imported module) and one of its functions of
    that name, starting on the line the text starts on, must hold ``py``'s instructions, names and constants.
    Raises :class:`OSError` otherwise, with the fix; the callers treat it as code with no source (numba compiles
    the loaded bytecode)."""
    code = py.__code__
    lines, first = inspect.getsourcelines(py)
    top = _compiled(code.co_filename, "".join(linecache.getlines(code.co_filename, py.__globals__)))
    if top is None or not any(k.co_name == code.co_name and k.co_firstlineno == first and _same_code(k, code)
                              for k in _code_objects(top)):
        raise OSError(f"the source of {py.__qualname__} in {code.co_filename} (line {code.co_firstlineno}) is not the "
                      f"code this process runs: the file changed after the function was defined; import the module "
                      f"or run the cell again, or restore the file")
    return textwrap.dedent("".join(lines))


def names_of(py) -> collections.ChainMap:
    """The names the body of ``py`` reads from outside it: its closure's cells (where a cell and a module
    global share a name, the cell is what the function reads), then its module's globals."""
    cells = {}
    for name, cell in zip(py.__code__.co_freevars, py.__closure__ or ()):
        try:
            cells[name] = cell.cell_contents
        except ValueError:                      # a cell not yet bound
            pass
    return collections.ChainMap(cells, py.__globals__)


def _code_objects(code):
    yield code
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _code_objects(c)


def _globals_used(code) -> dict[str, set[str]]:
    """Global names read by ``code`` (nested code included), each with the attributes read off it."""
    out: dict[str, set[str]] = {}
    for co in _code_objects(code):
        last = None
        for ins in dis.get_instructions(co):
            if ins.opname == "LOAD_GLOBAL":
                last = ins.argval
                out.setdefault(last, set())
            elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and last is not None:
                out[last].add(ins.argval)
                last = None
            else:
                last = None
    return out


def _code_bytes(code) -> bytes:
    parts = []
    for co in _code_objects(code):
        consts = tuple(c if not isinstance(c, types.CodeType) else "<code>" for c in co.co_consts)
        parts.append(repr((co.co_code, consts, co.co_names, co.co_varnames, co.co_freevars, co.co_cellvars,
                           co.co_argcount, co.co_kwonlyargcount, co.co_flags)).encode())
    return b"\x00".join(parts)


def _value_bytes(v) -> bytes | None:
    """Bytes of a compile-time constant, or None if ``v`` is not one."""
    if v is None or isinstance(v, (bool, int, float, complex, str, bytes)):
        return repr((type(v).__name__, v)).encode()
    if isinstance(v, np.generic):
        return repr((v.dtype.str, v.item())).encode()
    if isinstance(v, np.ndarray):
        return repr((v.dtype.str, v.shape)).encode() + np.ascontiguousarray(v).tobytes()
    if isinstance(v, np.dtype):
        return repr(v).encode()
    if isinstance(v, enum.Enum):
        return repr((type(v).__qualname__, v.name, v.value)).encode()
    if isinstance(v, type) and issubclass(v, enum.Enum):
        return repr((v.__module__, v.__qualname__, [(m.name, m.value) for m in v])).encode()
    if isinstance(v, tuple):
        items = [_value_bytes(e) for e in v]
        return None if any(i is None for i in items) else b"(" + b",".join(items) + b")"
    return None


#: how compiled functions are named (part of every key: a kernel cached under an older scheme is rebuilt);
#: the engine's own functions are ``<qualname>__e<engine key>`` (see ``ENGINE_MODULES``)
SYMBOLS = "qualname__k<key>; engine qualname__e<key>"
#: the engine's own modules: every kernel links their functions (cos, sin and log in arithmetic, the noise
#: generator, the blocked loop's helpers) from one shared set of fresh copies, named by a key of these
#: modules' sources and compiled once per machine (:func:`robustctl.engine.kernels.engine_linker`)
ENGINE_MODULES = ("robustctl.engine.vmath", "robustctl.engine.rng", "robustctl.engine.blocked",
                  "robustctl.engine.loop")
#: numba options of every fresh copy: it is only ever called from compiled code (a kernel's entries, which
#: have the wrappers), so it gets no CPython or C wrapper of its own (about 0.3 CPU s of a first compile)
INNER = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}


def boundscheck() -> bool:
    """``ROBUSTCTL_BOUNDSCHECK`` is set: numba compiles with bounds checks (and the engine runs the numba builds,
    C having none)."""
    return bool(os.environ.get("ROBUSTCTL_BOUNDSCHECK"))


def versions() -> bytes:
    return repr((sys.version_info[:3], np.__version__, numba.__version__, llvmlite.__version__,
                 platform.machine(), os.environ.get("ROBUSTCTL_BOUNDSCHECK", ""), SYMBOLS, sorted(INNER.items()))).encode()


class Linker:
    """Relink a set of slot functions into fresh numba functions and compute their key."""

    def __init__(self, engine=None, suffix: str = "", cache_with=None):
        #: ``engine(obj, where) -> (dispatcher, key)`` links a function of ``ENGINE_MODULES`` (shared
        #: copies, not this linker's own); the engine's linker itself has none
        self._engine = engine
        self._shared: dict[int, Dispatcher] = {}
        #: the engine's linker names its copies as it makes them (its key is known first) and caches
        #: each on its own (``cache_with(py_func)``: a numba cache object)
        self._suffix, self._cache_with = suffix, cache_with
        self._done: dict[int, Dispatcher] = {}
        self._order: list = []                     # originals, for the digest and reports
        self._hash = hashlib.sha256(versions())
        #: False when some function has no importable home (``__main__``, a notebook, stdin, a closure)
        self.cacheable = True
        self.why_not_cacheable = ""
        self.boundscheck = boundscheck()

    def digest(self, *extra: bytes) -> str:
        h = self._hash.copy()
        for e in extra:
            h.update(e)
        return h.hexdigest()[:24]

    def name_for(self, key: str) -> None:
        """Rename every fresh copy to ``<qualname>__k<key>`` (before it compiles; see the module's docstring)."""
        for disp in self._done.values():
            disp.py_func.__qualname__ = f"{disp.py_func.__qualname__}__k{key}"   # fresh per Linker: once

    def link(self, obj, where: str) -> Dispatcher:
        py, opts = python_function(obj)
        if py is None:
            raise KernelBuildError(f"{where} is {obj!r}, not a function. Fix: give a Python function "
                                   f"(plain, staticmethod or numba) with the slot's arguments.")
        key = id(py)
        if key in self._done:
            return self._done[key]
        if key in self._shared:
            return self._shared[key]
        if self._engine is not None and py.__module__ in ENGINE_MODULES:
            disp, engine_key = self._engine(obj, where)
            self._shared[key] = disp
            self._hash.update(repr(("engine", engine_key, py.__module__, py.__qualname__)).encode())
            return disp
        self._note_home(py, where)
        g = dict(py.__globals__)              # a snapshot: compile-time globals are frozen at link time
        closure = None
        if py.__closure__:
            closure = tuple(types.CellType(self._value(cell.cell_contents, set(), f"{where}: closure {name}"))
                            for name, cell in zip(py.__code__.co_freevars, py.__closure__))
        fresh = types.FunctionType(py.__code__, g, py.__name__, py.__defaults__, closure)
        fresh.__qualname__, fresh.__module__ = py.__qualname__ + self._suffix, py.__module__
        fresh.__kwdefaults__ = py.__kwdefaults__
        if self.boundscheck:
            opts = {**opts, "boundscheck": True}
        disp = numba.njit(**opts, **INNER)(fresh)
        if self._cache_with is not None:
            disp._cache = self._cache_with(fresh)
        self._done[key] = disp
        self._order.append(py)
        self._hash.update(repr((py.__module__, py.__qualname__, sorted(opts.items()))).encode())
        self._hash.update(_code_bytes(py.__code__))
        if py.__defaults__:
            self._hash.update(b"defaults" + (_value_bytes(py.__defaults__) or repr(py.__defaults__).encode()))
        for name, attrs in sorted(_globals_used(py.__code__).items()):
            if name not in py.__globals__:
                self._hash.update(b"builtin:" + name.encode())
                continue
            g[name] = self._value(py.__globals__[name], attrs, f"{py.__module__}.{name}")
        return disp

    def _note_home(self, py, where):
        if not self.cacheable:
            return
        fname = py.__code__.co_filename
        if py.__module__ == "__main__" or py.__module__ is None:
            self.cacheable, self.why_not_cacheable = False, f"{where} is defined in __main__"
        elif py.__closure__:
            self.cacheable, self.why_not_cacheable = False, f"{where} is a closure"
        elif not os.path.isfile(fname):
            self.cacheable, self.why_not_cacheable = False, f"{where} has no source file ({fname})"

    def _value(self, v, attrs: set[str], where: str):
        """The value a relinked function sees for global ``where`` (hashing it on the way)."""
        py, _ = python_function(v)
        if py is not None:
            self._hash.update(b"fn:" + where.encode())
            return self.link(v, where)
        if isinstance(v, types.ModuleType):
            self._hash.update(b"mod:" + v.__name__.encode())
            if v.__name__.split(".")[0] in _LIBRARY_ROOTS:
                return v
            proxy = None
            for a in sorted(attrs):
                sub = getattr(v, a, None)
                if python_function(sub)[0] is not None:
                    if proxy is None:
                        proxy = types.ModuleType(v.__name__)
                        proxy.__dict__.update(vars(v))
                    setattr(proxy, a, self.link(sub, f"{v.__name__}.{a}"))
                else:
                    b = _value_bytes(sub)
                    self._hash.update(a.encode() + b"=" + (b if b is not None else type(sub).__name__.encode()))
            return proxy if proxy is not None else v
        b = _value_bytes(v)
        if b is not None:
            self._hash.update(where.encode() + b"=" + b)
        else:
            # numba types, ufuncs, classes...: their identity is their repr (unless it is an address)
            r = repr(v)
            r = type(v).__qualname__ if " at 0x" in r else r
            self._hash.update(where.encode() + b"~" + type(v).__qualname__.encode() + r.encode()[:400])
        return v

    def functions(self) -> list:
        """Every original function linked, callees included (for reports and ``cache info``)."""
        return list(self._order)
