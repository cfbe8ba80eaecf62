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
    return np.array2string(arr, precision=6, threshold=12)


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
