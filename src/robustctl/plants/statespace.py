"""LTI plant with outputs: xdot = A x + B u + d, y = C x + D u (the law measures y, not x).

Build it from matrices or from a python-control model::

    import control
    plant = StateSpace.from_control(control.tf([1.0], [1.0, 0.4, 1.0]))   # or control.ss(A, B, C, D)
    plant = StateSpace(A=A, B=B, C=C, D=D)

The model must be continuous-time (robustctl samples the law itself every ``Ts``). The engine
measures y_k = C x_k + D v_{k-1} at each control tick, v_{k-1} the input held over the previous
period (zero at the first tick): a direct feedthrough sees the command already applied, never
the one being computed.
"""
from __future__ import annotations

from dataclasses import dataclass

from .._validate import as_matrix, fail
from ..component import Mat
from .base import Plant
from .linear import deriv


def output(t, x, u, p, y):
    q, n = p.C.shape
    m = p.D.shape[1]
    for i in range(q):
        acc = 0.0
        for j in range(n):
            acc += p.C[i, j] * x[j]
        for j in range(m):
            acc += p.D[i, j] * u[j]
        y[i] = acc


def _names(given, n, stem, what):
    if not given:
        return tuple(f"{stem}{i + 1}" for i in range(n))
    names = tuple(str(s) for s in given)
    if len(names) != n:
        fail(what, given, f"has {len(names)} names for {n} channels", f"give {n} names or none")
    return names


@dataclass(frozen=True)
class StateSpace(Plant):
    """xdot = A x + B u + d, y = C x + D u with A (n, n), B (n, m), C (q, n), D (q, m); ``states``,
    ``inputs``, ``outputs``: optional channel names (default x1.., u1.., y1..)."""

    A: Mat[None, None] = ((0.0,),)
    B: Mat["nx", None] = ((1.0,),)
    C: Mat[None, "nx"] = ((1.0,),)
    D: Mat["ny", "nu"] = ((0.0,),)
    states: tuple = ()
    inputs: tuple = ()
    outputs: tuple = ()
    deriv = staticmethod(deriv)
    output = staticmethod(output)

    def __post_init__(self):
        A = as_matrix("A", self.A)
        if A.size == 0:
            fail("A", self.A, "has no states (a static gain)", "give a model with at least one state")
        if A.shape[0] != A.shape[1]:
            fail("A", self.A, f"has shape {A.shape}", "give a square state matrix")
        B = as_matrix("B", self.B, (A.shape[0], None))
        C = as_matrix("C", self.C, (None, A.shape[0]))
        as_matrix("D", self.D, (C.shape[0], B.shape[1]))
        _names(self.states, A.shape[0], "x", "states")
        _names(self.inputs, B.shape[1], "u", "inputs")
        _names(self.outputs, C.shape[0], "y", "outputs")

    @property
    def state_names(self):
        return _names(self.states, as_matrix("A", self.A).shape[0], "x", "states")

    @property
    def input_names(self):
        return _names(self.inputs, as_matrix("B", self.B).shape[1], "u", "inputs")

    @property
    def output_names(self):
        return _names(self.outputs, as_matrix("C", self.C).shape[0], "y", "outputs")

    @property
    def matrices(self):
        return tuple(as_matrix(k, getattr(self, k)) for k in "ABCD")

    @classmethod
    def from_control(cls, sys) -> "StateSpace":
        """The plant of a continuous-time python-control model (``control.ss``, ``control.tf``; a transfer
        function is realised with ``control.tf2ss``), with its state, input and output labels."""
        import control
        if isinstance(sys, control.TransferFunction):
            sys = control.tf2ss(sys)
        if not isinstance(sys, control.StateSpace):
            kind = type(sys).__name__
            fix = ("for a control.nlsys use robustctl.plants.nlsys.from_nlsys(sys) (update functions numba compiles), "
                   "or write a robustctl Plant (docs/components.md)") if isinstance(sys, control.InputOutputSystem) \
                else "give a control.ss or control.tf model"
            fail("sys", kind, "is not a linear python-control model (StateSpace or TransferFunction)", fix)
        if sys.nstates == 0:
            fail("sys", "a static gain", "has no states", "give a model with at least one state")
        if sys.isdtime(strict=True):
            fail("sys.dt", sys.dt, "is a discrete-time model; robustctl integrates a continuous-time plant and samples "
                 "the law itself every Ts", "give the continuous-time model (dt = 0), e.g. control.ss(A, B, C, D)")
        tup = lambda M: tuple(map(tuple, M.tolist()))   # noqa: E731
        return cls(A=tup(sys.A), B=tup(sys.B), C=tup(sys.C), D=tup(sys.D), states=tuple(sys.state_labels),
                   inputs=tuple(sys.input_labels), outputs=tuple(sys.output_labels))
