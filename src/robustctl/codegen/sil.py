"""Software in the loop at Monte Carlo scale: the C that ``robustctl codegen`` writes, run as the law of a batch.

:func:`sil` marks a law so that :func:`robustctl.simulate` runs, in place of the law's Python, the files
:func:`robustctl.codegen.generate` writes for it at the run's period (``<name>.h``, ``<name>.c``: the
code you flash, parameters compiled in), compiled on their own and linked into the C build of the
closed loop (:mod:`robustctl.engine.cloop`). Every sample of the batch calls ``<name>_init`` and
``<name>_step`` through the header's interface, the engine's vectors converted to the law's precision
and back. In float64 the result is bit-identical to the Python law on the same engine (tested); in
float32 :func:`compare` reports how far the float build moves each state and command, per channel,
over the whole batch. The files are kept in the cache folder of the build (``result.info["sil"]``).

Software-in-the-loop testing usually replays one recorded run through the target's code; this replays a
whole study: every plant, disturbance and noise draw of the batch meets the generated law.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .._validate import choice, fail

__all__ = ["sil", "compare"]

_CLASSES: dict = {}


def sil(law, *, precision: str = "float64", name: str = "law"):
    """``law`` as its generated C (a copy of the law whose class says so; parameters, sizes and slots are
    the law's own, so every check of :func:`robustctl.simulate` still applies).

    Parameters
    ----------
    law : Controller
        Any law :func:`robustctl.codegen.generate` translates.
    precision : {"float64", "float32"}
        The precision of the generated code.
    name : str
        The C prefix of its symbols (a C identifier not beginning with ``rc``, the C loop's prefix), as
        ``robustctl codegen --name``.

    Examples
    --------
    >>> import robustctl as rc
    >>> from robustctl.codegen.sil import sil
    >>> from robustctl.controllers.state_feedback import StateFeedback
    >>> from robustctl.plants.pendulum import Pendulum
    >>> law = StateFeedback(K=[[8.0, 2.5]])
    >>> py = rc.simulate(Pendulum(), law, [0.7, 0.0], t_final=1.0, Ts=1e-3)
    >>> c = rc.simulate(Pendulum(), sil(law), [0.7, 0.0], t_final=1.0, Ts=1e-3)   # doctest: +SKIP
    >>> bool((c.x == py.x).all())                                                     # doctest: +SKIP
    True
    """
    from ..controllers.base import Controller
    from .c import check_c_name
    if not isinstance(law, Controller):
        fail("law", type(law).__name__, "is not a Controller", "pass a robustctl law")
    precision = choice("precision", precision, ("float64", "float32"))
    check_c_name("name", name)
    if name[:2].lower() == "rc":
        fail("name", name, "begins with rc, the prefix of the C loop's own symbols (rc_ctrl_init, rcc_params ...) "
             "that the law's header would clash with", "give another name (law, quad, ...)")
    if name == "kernel":
        fail("name", name, "is the name of the C loop's own kernel.c, which the law's kernel.c would overwrite",
             "give another name (law, quad, ...)")
    base = _law_class(type(law))
    key = (base, precision, name)
    cls = _CLASSES.get(key)
    if cls is None:
        cls = type(f"{base.__name__}C{precision[-2:]}", (base,), {"_rc_generated": (precision, name),
                                                                    "__module__": base.__module__,
                                                                    "__doc__": base.__doc__})
        _CLASSES[key] = cls
    return _copy_as(law, cls)


def plain(law):
    """The law itself of a :func:`sil` copy (its own class), or ``law`` if it is not one."""
    base = _law_class(type(law))
    return law if base is type(law) else _copy_as(law, base)


def _law_class(cls):
    """The law's own class beneath any :func:`sil` subclass."""
    while getattr(cls, "_rc_generated", None) is not None:
        cls = cls.__mro__[1]
    return cls


def _copy_as(law, cls):
    """``law``'s fields (not its cached compiled entries) on an instance of ``cls`` (frozen: no __init__ rerun)."""
    obj = object.__new__(cls)
    for k, v in vars(law).items():
        if not k.startswith("_rc_"):
            object.__setattr__(obj, k, v)
    return obj


def compare(plants, law, x0, *, precision: str = "float32", **kw) -> tuple[pd.DataFrame, dict]:
    """How far the generated C of ``law`` in ``precision`` moves a batch from the Python law: a table with
    one row per state and per command (max and p95 over the batch of max |C - Python| over time,
    the same relative to the Python run's max |value|) and a row ``status`` (samples whose status
    differs), and the two results ({"python": ..., "c": ...}). ``kw``: the rest of
    :func:`robustctl.simulate`'s arguments (the same for both runs)."""
    from ..engine import simulate
    py = simulate(plants, law, x0, kernel="scalar", **kw)
    c = simulate(plants, sil(law, precision=precision), x0, kernel="scalar", **kw)
    rows = []
    for what, names, a, b in (("state", py.state_names, py.x, c.x), ("command", py.input_names, py.u, c.u)):
        for j, n in enumerate(names):
            d = np.nanmax(np.abs(b[..., j] - a[..., j]), axis=1)
            scale = max(float(np.nanmax(np.abs(a[..., j]))), 1e-300)
            rows.append({"channel": n, "kind": what, "max_abs": float(np.nanmax(d)),
                         "p95_abs": float(np.nanpercentile(d, 95)), "max_rel": float(np.nanmax(d)) / scale})
    rows.append({"channel": "status", "kind": "samples", "max_abs": float(np.sum(py.status != c.status)),
                 "p95_abs": np.nan, "max_rel": float(np.mean(py.status != c.status))})
    return pd.DataFrame(rows).set_index("channel"), {"python": py, "c": c}
