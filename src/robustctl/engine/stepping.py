"""The open-loop step API: the plant of a closed loop advanced one period by a command from outside.

:func:`open_loop` takes the keywords of :func:`~robustctl.engine.simulate` (plant or batch of plants,
x0, horizon, reference, disturbance, noise, sensor, limits, actuator, substeps, method, seeds, ...) and
returns an :class:`OpenLoop`: ``observe()`` gives what a law would measure at the current period (the
same noise, delay and reference as the run), ``advance(u)`` applies the command through the same
limits and actuator and integrates the plant over one period with the same substeps, tableau,
disturbance and held noise. It is the closed-loop kernel's own code (:mod:`.loop`: the closed loop
runs the same per-period functions that :func:`.loop.observe_one` and :func:`.loop.advance_one` call), so
a law fed through it gives :func:`simulate`'s trajectory bit for bit; one call steps every sample of the
batch. It runs on the scalar kernel's C build of the combination (:class:`.cloop.Stepper`: the same
library as :func:`simulate`'s, no numba compiled), else on numba's build (the same bits);
``OpenLoop.build`` says which. The Gymnasium environments (:mod:`robustctl.gym`) are built on it.
"""
from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .result import Status
from . import cloop
from .simulate import _OPEN_LOOP, _closed_loop_kernel, _reference_table, _scalar_c_build, simulate

__all__ = ["OpenLoop", "open_loop"]

_OK, _DIVERGED = int(Status.OK), int(Status.DIVERGED)      # plain ints: an enum's attribute costs a microsecond


def open_loop(**kwargs) -> "OpenLoop":
    """The plant(s) of ``simulate(**kwargs)`` as an :class:`OpenLoop` (every input checked as there).

    Parameters
    ----------
    **kwargs
        The keywords of :func:`~robustctl.engine.simulate`; ``controller`` is used for its sizes and
        checks only (``record_every`` and ``kernel`` are ignored).

    Returns
    -------
    OpenLoop
        At period 0 of every sample (call :meth:`OpenLoop.reset` to start again).
    """
    grab: dict = {}
    kwargs = {**kwargs, "record_every": 2**62}
    kwargs.pop("kernel", None)
    token = _OPEN_LOOP.set(grab)
    try:
        simulate(**kwargs)
    finally:
        _OPEN_LOOP.reset(token)
    return OpenLoop(grab)


class OpenLoop:
    """N plants stepped in lockstep or one by one by commands from outside (made by :func:`open_loop`).

    Attributes: ``x`` (N, nx) the states, ``v`` (N, nu) the plant inputs held over the last period,
    ``u`` (N, nu) the limited commands, ``steps`` (N,) each sample's period index k, ``status`` (N,)
    :class:`~robustctl.engine.result.Status` values (the divergence rule of the engine, and the plant's
    ``state_bounds`` as :func:`simulate` applies them), ``seeds`` (N,) the noise seeds, ``nsteps``
    the horizon in periods, ``r`` (nsteps + 1, nr) the reference on the period grid.

    Parameters
    ----------
    grab : dict
        What :func:`open_loop` collected from :func:`simulate`.
    """

    def __init__(self, grab: dict):
        self.classes, self.recs, self.cfg = grab["classes"], grab["recs"], grab["cfg"]
        self.plant, self.controllers = grab["plant"], grab["controllers"]
        self.x0, self.seeds = grab["X0"].copy(), grab["seeds"].copy()
        self.N, self.nx = self.x0.shape
        self.nu, self.ny, self.nr = self.cfg.nu, self.cfg.meas_std.shape[0], self.cfg.nr
        self.nsteps, self.Ts, self.t0 = self.cfg.nsteps, self.cfg.Ts, self.cfg.t0
        self.lo, self.hi = self.plant.bounds()
        self._bounded = not (np.isinf(self.lo).all() and np.isinf(self.hi).all())
        # the scalar kernel's C build of this combination where it can be made (the same bits), else numba's
        cl = None if cloop.generated_law(grab["components"][1]) is not None else \
            _scalar_c_build(self.classes, grab["components"], self.recs, grab["sizes"], self.cfg)
        #: the build the steps run on: "c" or "numba"
        self.build = "numba" if cl is None else "c"
        if cl is None:
            kernel = _closed_loop_kernel(*self.classes)
            self.r = _reference_table(self.classes[2], self.recs[2], self.cfg)
        else:
            self.r = cloop.tabulate(cl, self.recs[2], self.cfg, self.classes[2].__name__)
        self.x = self.x0.copy()
        N, nu = self.N, self.nu
        self.v, self.u, self._uprev = np.zeros((N, nu)), np.zeros((N, nu)), np.zeros((N, nu))
        self._dn = np.zeros((N, self.cfg.nd))
        self._ybuf = np.zeros((N, self.cfg.delay + 1, self.ny))
        self.y = np.zeros((N, self.ny))
        self.steps = np.zeros(N, dtype=np.int64)
        self.status = np.zeros(N, dtype=np.int8)
        self.t_fail = np.full(N, np.nan)
        P, _, _, Q, AP = self.recs
        if cl is None:
            self._observe = kernel.prepare("observe_range", P, self.x, self.v, self.seeds, self.steps, self.cfg,
                                           self._ybuf, self.y, self.status, self.t_fail, 0, N)
            self._advance = kernel.prepare("advance_range", P, Q, AP, self.x, self.u.copy(), self.v, self.u,
                                           self._uprev, self._dn, self.seeds, self.steps, self.cfg, self.status,
                                           self.t_fail, 0, N)
        else:
            stepper = cloop.Stepper(cl, self.cfg)
            self._observe = lambda P, X, V, seeds, steps, cfg, ybuf, Y, status, t_fail, a, b: stepper.observe(
                P, X, V, seeds, steps, ybuf, Y, status, t_fail, a, b)
            self._advance = lambda P, Q, AP, X, U, V, ULIM, UPREV, DN, seeds, steps, cfg, status, t_fail, a, b: \
                stepper.advance(P, Q, AP, X, U, V, ULIM, UPREV, DN, seeds, steps, status, t_fail, a, b)
        self._U = np.zeros((N, nu))

    def _range(self, i) -> tuple[int, int]:
        """Rows ``a .. b - 1`` of sample ``i`` (all when None); an index outside 0 .. N - 1 is refused before any
        compiled code sees it (it would write outside the arrays)."""
        if i is None:
            return 0, self.N
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)) or not 0 <= i < self.N:
            raise ParameterError(f"`i` = {i!r}: not a sample of this batch. Fix: give an integer 0 .. {self.N - 1}, "
                                 f"or None for every sample")
        return int(i), int(i) + 1

    def reset(self, i: int | None = None, *, x0=None, seed=None) -> None:
        """Period 0 again for sample ``i`` (all when None): state ``x0`` (default the run's), noise seed
        ``seed`` (default unchanged), held input, rate limit, noise and delay line cleared."""
        idx = slice(*self._range(i))
        self.x[idx] = self.x0[idx] if x0 is None else np.asarray(x0, dtype=float)
        if seed is not None:
            self.seeds[idx] = np.asarray(seed, dtype=np.uint64)
        for a in (self.v, self.u, self._uprev, self._dn, self._ybuf):
            a[idx] = 0.0
        self.steps[idx], self.status[idx], self.t_fail[idx] = 0, _OK, np.nan

    def observe(self, i: int | None = None) -> np.ndarray:
        """The measurement y_k (N, ny) of every sample (or sample ``i``, then (ny,)) at its period k, as the
        law sees it in :func:`simulate` (sensor noise and delay); advances the delay line, so call it once
        per period, before :meth:`advance`. A sample whose plant output raises (a division by zero) reads NaN
        and stops with status RAISED at t_k."""
        a, b = self._range(i)
        P = self.recs[0]
        self._observe(P, self.x, self.v, self.seeds, self.steps, self.cfg, self._ybuf, self.y, self.status,
                      self.t_fail, a, b)
        return self.y if i is None else self.y[i]

    def reference(self) -> np.ndarray:
        """r_k (N, nr) of every sample at its period k (the last period's after the horizon)."""
        return self.r[np.minimum(self.steps, self.nsteps)]

    def advance(self, u, i: int | None = None) -> None:
        """Hold command ``u`` ((N, nu), or (nu,) for sample ``i``) over one period: limited, through the
        actuator, the plant integrated; ``steps`` + 1 and ``status`` updated (a failed sample stays put)."""
        a, b = self._range(i)
        U = np.asarray(u, dtype=float)
        if U.shape != ((self.N, self.nu) if i is None else (self.nu,)):
            raise ParameterError(f"the command has shape {U.shape}, not "
                                 f"{(self.N, self.nu) if i is None else (self.nu,)}. Fix: give nu = {self.nu} "
                                 f"values per sample")
        self._U[a:b] = U
        P, _, _, Q, AP = self.recs
        self._advance(P, Q, AP, self.x, self._U, self.v, self.u, self._uprev, self._dn, self.seeds, self.steps,
                      self.cfg, self.status, self.t_fail, a, b)
        if not self._bounded:
            return
        out = ((self.x[a:b] < self.lo) | (self.x[a:b] > self.hi)).any(axis=1) & (self.status[a:b] == _OK)
        if out.any():                          # the plant's bounds, as simulate applies them to its records
            j = a + np.flatnonzero(out)
            self.status[j] = _DIVERGED
            self.t_fail[j] = self.t0 + self.steps[j] * self.Ts
