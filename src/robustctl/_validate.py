"""Input checks shared by every component (one helper, one message style).

Messages follow "`field` = value: problem. Fix: ...".
"""
from __future__ import annotations

import difflib
import math
from typing import Iterable

import numpy as np

from .errors import ParameterError, UnknownNameError


def _fmt(value) -> str:
    try:
        arr = np.asarray(value)
    except ValueError:                       # ragged nested sequences
        return repr(value)
    if arr.ndim == 0 or arr.dtype == object:
        return repr(value)
    return " ".join(np.array2string(arr, precision=6, threshold=12).split())     # one line, also for matrices


def fail(field: str, value, problem: str, fix: str):
    raise ParameterError(f"`{field}` = {_fmt(value)}: {problem}. Fix: {fix}.")


def as_vector(field: str, value, n: int | None = None, *, finite: bool = True) -> np.ndarray:
    """Return ``value`` as a float64 vector of length ``n`` (a scalar is broadcast)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        fail(field, value, "is not numeric", "give a number or a list of numbers")
    if arr.ndim == 0 and n is not None:
        arr = np.full(n, float(arr))
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        want = f"({n},)" if n is not None else "(n,)"
        fail(field, value, f"has shape {arr.shape}, expected {want}", f"give {n if n else 'n'} numbers")
    if finite and not np.all(np.isfinite(arr)):
        fail(field, value, "contains NaN or infinity", "give finite numbers")
    return arr


def std_vector(field: str, value, n: int | None = None) -> np.ndarray:
    """Standard deviations: finite and >= 0; a scalar broadcasts to ``n`` channels."""
    try:
        s = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        s = np.array([np.nan])
    if s.ndim != 1 or not np.all(np.isfinite(s)) or np.any(s < 0):
        fail(field, value, "must be finite and >= 0 (a standard deviation)", "give non-negative numbers")
    if n is None:
        return s
    return np.full(n, float(s[0])) if s.size == 1 else as_vector(field, s, n)


def as_matrix(field: str, value, shape: tuple[int | None, int | None] | None = None) -> np.ndarray:
    try:
        arr = np.atleast_2d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        fail(field, value, "is not numeric", "give a matrix of numbers")
    if arr.ndim != 2:
        fail(field, value, f"has {arr.ndim} dimensions", "give a 2-D matrix")
    if shape is not None:
        for ax, want in enumerate(shape):
            if want is not None and arr.shape[ax] != want:
                fail(field, value, f"has shape {arr.shape}, expected {shape}",
                     f"give a matrix of shape {tuple(s if s else 'any' for s in shape)}")
    if not np.all(np.isfinite(arr)):
        fail(field, value, "contains NaN or infinity", "give finite numbers")
    return arr


def finite(field: str, value) -> float:
    if isinstance(value, (bool, np.bool_, str, bytes)):          # float(True) is 1.0, float("0.01") parses: neither
        fail(field, value, f"is {_a(value)}, not a number", "give a real number")   # is a number given as one
    try:
        v = float(value)
    except (TypeError, ValueError):
        fail(field, value, "is not a number", "give a real number")
    if not math.isfinite(v):
        fail(field, value, "is not finite", "give a finite real number")
    return v


def positive(field: str, value, *, strict: bool = True) -> float:
    v = finite(field, value)
    if (strict and v <= 0) or (not strict and v < 0):
        fail(field, value, "must be " + ("> 0" if strict else ">= 0"),
             "give a positive value" if strict else "give a non-negative value")
    return v


def positive_vector(field: str, value, n: int | None = None, *, strict: bool = True) -> np.ndarray:
    arr = as_vector(field, value, n)
    bad = arr <= 0 if strict else arr < 0
    if np.any(bad):
        fail(field, value, "has entries " + ("<= 0" if strict else "< 0") + f" at index {np.flatnonzero(bad).tolist()}",
             "every entry must be " + ("> 0" if strict else ">= 0"))
    return arr


def in_range(field: str, value, lo: float, hi: float, *, closed: bool = True) -> float:
    v = finite(field, value)
    ok = lo <= v <= hi if closed else lo < v < hi
    if not ok:
        br = "[]" if closed else "()"
        fail(field, value, f"must lie in {br[0]}{lo}, {hi}{br[1]}", f"give a value between {lo} and {hi}")
    return v


def positive_int(field: str, value, *, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (
            isinstance(value, float) and value.is_integer()):
        fail(field, value, "is not a whole number", f"give an integer >= {minimum}")
    v = int(value)
    if v < minimum:
        fail(field, value, f"must be >= {minimum}", f"give an integer >= {minimum}")
    return v


def _a(v) -> str:
    name = type(v).__name__
    return ("an " if name[:1] in "aeiou" else "a ") + name


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def declared_int(field: str, value, owner: str = "") -> int:
    """A declared ``int`` field: an integer (NumPy's too) or a float that is exactly whole (3.0 -> 3).
    2.7, True, "3" and values outside int64 are refused (never truncated)."""
    who = f" ({owner} declares `{field}: int`)" if owner else ""
    if not _is_number(value) or (isinstance(value, (float, np.floating)) and not float(value).is_integer()):
        fail(field, value, f"is {_a(value)}, not a whole number{who}",
             f"give an integer, e.g. {round(value) if _is_number(value) and math.isfinite(value) else 1}")
    v = int(value)
    if not -2**63 <= v < 2**63:
        fail(field, value, f"is outside the 64-bit integer range{who}", "give a smaller integer")
    return v


def declared_bool(field: str, value, owner: str = "") -> bool:
    """A declared ``bool`` field: True or False (NumPy's too); "False", 0 and 1 are refused."""
    if not isinstance(value, (bool, np.bool_)):
        who = f" ({owner} declares `{field}: bool`)" if owner else ""
        fail(field, value, f"is {_a(value)}, not a boolean{who}", "give True or False (TOML: true or false)")
    return bool(value)


def declared_float(field: str, value, owner: str = ""):
    """A declared ``float`` field: a real number (an int is fine; +-inf is allowed, as "no limit"); NaN,
    booleans and strings are refused. Returns ``value`` unchanged."""
    who = f" ({owner} declares `{field}: float`)" if owner else ""
    if not _is_number(value):
        fail(field, value, f"is {_a(value)}, not a number{who}", "give a real number")
    if math.isnan(value):
        fail(field, value, f"is NaN{who}", "give a real number")
    return value


#: exact types of a plain real number (a bool is not one)
_PLAIN = frozenset({float, int, np.float64, np.float32, np.int64, np.int32})


def numeric_entries(field: str, value, owner: str = "") -> None:
    """Every entry of a declared vector or matrix is a real number (no string, boolean, None); none is NaN."""
    flat = (value,) if type(value) in _PLAIN else value if type(value) in (tuple, list) else None
    if flat is not None and all(type(v) in _PLAIN for v in flat):        # the common case, without NumPy
        if any(v != v for v in flat):
            arr = np.asarray(flat, dtype=float)
        else:
            return
    elif isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        arr = value
    else:
        try:
            items = np.asarray(value, dtype=object).ravel()
        except ValueError:                          # ragged: the shape check says so
            return
        for i, v in enumerate(items):
            if not _is_number(v) and not isinstance(v, (list, tuple, np.ndarray)):
                raise ParameterError(f"`{field}` = {value!r}: has {type(v).__name__} {v!r} at flat index {i}, not a "
                                     f"number" + (f" ({owner})" if owner else "") + ". Fix: give numbers only.")
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return
    if arr.dtype.kind == "f" and np.isnan(arr).any():
        fail(field, value, f"has NaN at flat index {np.flatnonzero(np.isnan(arr.ravel())).tolist()}"
             + (f" ({owner})" if owner else ""), "give numbers (infinity is allowed where it means no limit)")


def choice(field: str, value, valid: Iterable[str]) -> str:
    valid = list(valid)
    if value not in valid:
        close = difflib.get_close_matches(str(value), valid, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise UnknownNameError(f"unknown {field} {value!r}{hint}; valid: {', '.join(valid)}")
    return value


def hurwitz(field: str, A: np.ndarray) -> None:
    eig = np.linalg.eigvals(A)
    if np.any(eig.real >= 0):
        fail(field, A, f"is not Hurwitz (eigenvalues {np.round(eig, 4).tolist()})",
             "choose a reference model whose eigenvalues all have negative real parts")


def nonsingular(field: str, M: np.ndarray, *, tol: float = 1e-12) -> None:
    s = np.linalg.svd(np.atleast_2d(M), compute_uv=False)
    if s.size == 0 or s.min() <= tol * max(1.0, s.max()):
        fail(field, M, f"is singular (smallest singular value {s.min() if s.size else 0:.3g})",
             "use a nominal input matrix of full rank")


SEED_MAX = 2**64 - 1


def seed(field: str, value) -> int:
    """A root seed: a whole number in [0, 2^64 - 1]. Floats, booleans and strings are refused
    (never truncated), and so are negative seeds (they would alias 2^64 - |s|)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        fail(field, value, f"is a {type(value).__name__}, not a whole number",
             "give an integer seed between 0 and 2^64 - 1, e.g. 2013")
    v = int(value)
    if not 0 <= v <= SEED_MAX:
        fail(field, value, "is outside [0, 2^64 - 1]", "give a non-negative integer seed below 2^64, e.g. 2013")
    return v


def seeds(field: str, values, n: int | None = None) -> np.ndarray:
    """Explicit per-sample seeds: each one a :func:`seed`; ``n`` entries (or one) when given."""
    if isinstance(values, np.ndarray) and values.dtype.kind == "u":
        arr = values.ravel()
    else:
        if isinstance(values, (str, bytes)) or np.ndim(values) == 0:
            values = [values]
        items = list(np.asarray(values, dtype=object).ravel())
        for i, v in enumerate(items):
            seed(f"{field}[{i}]", v.item() if isinstance(v, np.generic) else v)
        arr = np.array([int(v) for v in items], dtype=np.uint64)
    if arr.size == 0:
        fail(field, values, "is empty", "give one seed per sample (or one for all)")
    if n is not None and arr.size not in (1, n):
        fail(field, f"{arr.size} seeds", f"does not match the batch size {n}", f"give 1 or {n} seeds")
    return arr


def count(field: str, value, *, minimum: int = 1) -> int:
    """A count (samples, chunk size, grid points): a whole number >= ``minimum``; 2.5, True, "3" are refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        fail(field, value, f"is a {type(value).__name__}, not a whole number", f"give an integer >= {minimum}")
    v = int(value)
    if v < minimum:
        fail(field, value, f"must be >= {minimum}", f"give an integer >= {minimum}")
    return v


def memory_available() -> int | None:
    """Bytes this machine can still give (MemAvailable of /proc/meminfo, else free pages); None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import os
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def fits_in_memory(field: str, value, nbytes: float, fix: str, *, share: float = 0.5) -> None:
    """Refuse a request that needs more than ``share`` of the machine's available memory."""
    avail = memory_available()
    if avail is None or not math.isfinite(nbytes):
        if math.isfinite(nbytes):
            return
        avail = 0
    if nbytes > share * avail:
        fail(field, value, f"needs about {nbytes / 2**30:.3g} GiB, more than {share:.0%} of the "
             f"{avail / 2**30:.3g} GiB this machine has available", fix)
