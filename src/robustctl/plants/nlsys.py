"""A plant from a python-control ``control.nlsys`` model whose update (and output) functions numba can compile.

    import control
    sys = control.nlsys(updfcn, outfcn, states=2, inputs=1, outputs=1)
    Plant = from_nlsys(sys)                 # a robustctl Plant class; Plant() is the plant
    res = rc.simulate(Plant(), law, x0, t_final=5.0, Ts=0.01)

``updfcn(t, x, u, params)`` must return dx/dt as an array and ``outfcn(t, x, u, params)`` y, both
compilable by numba in nopython mode (NumPy arrays and ``math``/``np`` functions; see
docs/components.md) and neither reading ``params``: the engine calls them with ``params = None``
(give parameters as constants of the function, or write a robustctl Plant with declared fields
to vary them per sample). The disturbance ``d`` (one entry per state) is added to dx/dt. Without
``outfcn`` the law measures the full state. The functions are closures of the class, so its
kernel is compiled in memory (once per process), not cached on disk.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import fail
from .base import Plant

_MADE: dict = {}


def _check_compiles(fn, what: str, nx: int, nu: int):
    import numba
    try:
        numba.njit(fn)(0.0, np.zeros(nx), np.zeros(nu), None)
    except Exception as e:                              # numba's typing error, or the function's own
        msg = " ".join(str(e).split())[:300]
        fail(what, getattr(fn, "__qualname__", fn), f"cannot be compiled by numba ({type(e).__name__}: {msg})",
             "write it with NumPy arrays and math/np functions only, reading no `params` (the engine passes None), "
             "or write a robustctl Plant (docs/components.md)")


def from_nlsys(sys) -> type:
    """A :class:`~robustctl.plants.base.Plant` class running ``sys.updfcn`` (and ``sys.outfcn``) in the engine."""
    import control
    if not isinstance(sys, control.NonlinearIOSystem) or isinstance(sys, control.StateSpace):
        fail("sys", type(sys).__name__, "is not a control.nlsys model",
             "give control.nlsys(updfcn, outfcn, ...); for control.ss / control.tf use StateSpace.from_control")
    if sys.isdtime(strict=True):
        fail("sys.dt", sys.dt, "is a discrete-time model; robustctl integrates a continuous-time plant",
             "give the continuous-time model (dt = 0)")
    key = (sys.updfcn, sys.outfcn, tuple(sys.state_labels), tuple(sys.input_labels), tuple(sys.output_labels))
    if key in _MADE:
        return _MADE[key]
    nx, nu = sys.nstates, sys.ninputs
    f, g = sys.updfcn, sys.outfcn
    _check_compiles(f, "sys.updfcn", nx, nu)

    def deriv(t, x, u, d, p, dx):
        v = f(t, x, u, None)
        for j in range(dx.shape[0]):
            dx[j] = v[j] + d[j]

    ns = {"deriv": staticmethod(deriv), "state_names": tuple(sys.state_labels), "input_names": tuple(sys.input_labels),
          "__module__": __name__, "__doc__": f"python-control model {sys.name!r} (robustctl.plants.nlsys.from_nlsys)"}
    if g is not None:
        _check_compiles(g, "sys.outfcn", nx, nu)

        def output(t, x, u, p, y):
            w = g(t, x, u, None)
            for j in range(y.shape[0]):
                y[j] = w[j]
        ns.update(output=staticmethod(output), output_names=tuple(sys.output_labels))
    name = "".join(ch if ch.isalnum() else "_" for ch in str(sys.name)) or "NlSys"
    cls = dataclass(frozen=True)(type(name[0].upper() + name[1:], (Plant,), ns))
    _MADE[key] = cls
    return cls
