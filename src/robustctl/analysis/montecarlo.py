"""Monte Carlo over uncertain plants through the batch engine, in memory-bounded chunks.

:func:`run_chunked` splits N samples into chunks, runs each through :func:`robustctl.simulate`
(one kernel call per chunk, its samples on threads) with the per-sample seeds of the whole
study, and keeps only the per-sample numbers a ``reduce`` function extracts: a 10,000-sample
study never holds 10,000 trajectories. Chunking does not change any sample (seeds are per
sample). :func:`tracking_summary` is the usual reduction: status, settling time of the
normalised error, peak command, final error.

``PROGRESS``: None, or a function ``PROGRESS(done, total)`` called after every chunk
(``robustctl reproduce`` sets one that prints a line now and then during a long study).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .._validate import as_vector, positive_int
from ..engine import simulate
from ..engine.rng import derive_seeds
from .metrics import joint_settling_time

#: called as PROGRESS(samples done, samples in the study) after each chunk; None: silent
PROGRESS: Callable[[int, int], None] | None = None


def run_chunked(plants, controller, x0, *, seed: int, reduce: Callable, chunk: int = 1000, **kw) -> dict:
    """Run one sample per plant; ``x0`` is one state or one per plant; returns the concatenated
    ``reduce(result)`` dicts plus ``seeds`` (uint64 per sample, derived from ``seed``); ``kw`` go to
    :func:`robustctl.simulate` (``kernel="blocked"`` for the batch engine: a sample's bits depend on
    neither ``chunk`` nor the kernel's choice)."""
    n = len(plants)
    chunk = positive_int("chunk", chunk)
    seeds = derive_seeds(seed, n)
    x0 = np.asarray(x0, dtype=float)
    parts = []
    for i in range(0, n, chunk):
        j = min(n, i + chunk)
        xi = x0[i:j] if x0.ndim == 2 else x0
        ctrl = controller[i:j] if isinstance(controller, (list, tuple)) else controller
        parts.append(reduce(simulate(plants[i:j], ctrl, xi, seeds=seeds[i:j], **kw)))
        if PROGRESS is not None:
            PROGRESS(j, n)
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["seeds"] = seeds
    return out


def tracking_summary(tol, *, channels=None, u_channel: int = 0):
    """A ``reduce`` for :func:`run_chunked`: per sample ``status``, ``settle`` (first time after
    which every tracked channel j (default: the first len(tol)) stays within tol_j, NaN if it never does or the run failed),
    ``peak_u`` (max abs command ``u_channel``, before limits), ``final_err`` (max_j abs(e_j)/tol_j at
    the last record)."""
    tol = as_vector("tol", np.atleast_1d(tol))

    def reduce(res):
        e = res.error()
        e = e[:, :, :tol.size] if channels is None else e[:, :, channels]
        settle = np.where(res.ok, joint_settling_time(res.t, e, tol), np.nan)
        return {"status": res.status.copy(), "settle": settle, "peak_u": res.u_peak[:, u_channel].copy(),
                "final_err": np.max(np.abs(e[:, -1]) / tol, axis=1)}
    return reduce


def settled_by(summary: dict, deadline: float) -> np.ndarray:
    """Per sample of a :func:`tracking_summary` result: ran without failure and settled by ``deadline``."""
    return (summary["status"] == 0) & (summary["settle"] <= deadline)      # NaN settle compares False
