"""The contract every model block shares.

A component is a frozen dataclass holding configuration only. Its numerical behaviour is
one or more module-level numba functions named by class attributes; they receive the
component's parameters as the float64 vector returned by :meth:`Component.pack`, and every
quantity that changes in time is passed in and returned (written to an output array).
Nothing is stored on ``self`` after construction, so one component can serve any number
of samples, threads, or compiled kernels.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np


@dataclass(frozen=True)
class Component:
    #: names of the class attributes that hold this component's numba functions
    numba_functions: ClassVar[tuple[str, ...]] = ()

    def pack(self) -> np.ndarray:
        """Parameters as the float64 vector the numba functions read (layout documented per class)."""
        raise NotImplementedError

    def describe(self) -> dict:
        """Every field and its value, for summaries (JSON-ready)."""
        out = {"type": type(self).__name__}
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Component):
                v = v.describe()
            elif isinstance(v, np.ndarray):
                v = v.tolist()
            elif isinstance(v, tuple):
                v = [list(e) if isinstance(e, tuple) else e for e in v]
            out[f.name] = v
        return out

    @classmethod
    def function_refs(cls) -> dict[str, tuple[str, str]]:
        """(module, name) of each numba function, for the engine's kernel builder."""
        refs = {}
        for attr in cls.numba_functions:
            fn = getattr(cls, attr)
            py = getattr(fn, "py_func", fn)
            refs[attr] = (py.__module__, py.__name__)
        return refs


def evaluate_over_time(fn, p: np.ndarray, t, n: int, *extra) -> np.ndarray:
    """Call a component function ``fn(t, *extra, p, out)`` at one time or each of an array of times.

    Returns shape (n,) for a scalar ``t``, else (len(t), n). Used by the Python-side
    ``__call__`` of references and disturbances (the engine calls ``fn`` directly).
    """
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty((ts.size, n))
    for i, ti in enumerate(ts):
        fn(float(ti), *extra, p, out[i])
    return out[0] if np.ndim(t) == 0 else out
