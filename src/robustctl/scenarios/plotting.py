"""Figure helpers shared by scenarios (matplotlib's object API: no backend is chosen here)."""
from __future__ import annotations

from matplotlib.figure import Figure


class _Figures:
    """``plt.subplots`` without pyplot: a :class:`~matplotlib.figure.Figure` of its own, never registered
    with pyplot, so importing a scenario leaves a notebook's backend alone (``fig.savefig`` writes it)."""

    @staticmethod
    def subplots(nrows=1, ncols=1, *, figsize=None, **kw):
        fig = Figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, **kw)


plt = _Figures()


#: a line with more points than this is drawn as its min/max envelope over as many buckets
MAX_POINTS = 4000


def envelope(t, y, n: int = MAX_POINTS):
    """``(t, y)`` reduced to the min and the max of ``y`` over ``n`` equal buckets of samples (in
    time order): what a figure of ~1000 pixels can show, switching envelopes included. Shorter
    lines are returned unchanged."""
    import numpy as np
    t, y = np.asarray(t), np.asarray(y)
    if y.ndim != 1 or y.size <= 2 * n or t.shape != y.shape:
        return t, y
    k = y.size // n
    m = n * k
    tb, yb = t[:m].reshape(n, k), y[:m].reshape(n, k)
    with np.errstate(all="ignore"):
        finite = np.isfinite(yb)
        lo = np.where(finite, yb, np.inf).argmin(1)
        hi = np.where(finite, yb, -np.inf).argmax(1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    rows = np.arange(n)
    ti = np.stack([tb[rows, first], tb[rows, second]], 1).ravel()
    yi = np.stack([yb[rows, first], yb[rows, second]], 1).ravel()
    return np.concatenate([ti, t[m:]]), np.concatenate([yi, y[m:]])


def stacked(t, series, *, title: str, xlabel: str = "time [s]", sharex=True, figsize=None):
    """One axis per entry of ``series``: [(ylabel, [(y, label, style), ...]), ...]. A ylabel that
    contains "(log)" gets a logarithmic axis (plot magnitudes there)."""
    n = len(series)
    fig, axes = plt.subplots(n, 1, sharex=sharex, figsize=figsize or (7, 1.9 * n + 0.8), squeeze=False)
    for ax, (ylabel, lines) in zip(axes[:, 0], series):
        n_env = max(500, MAX_POINTS // max(1, len(lines)))     # a panel holds about MAX_POINTS buckets in all
        for y, label, *style in lines:
            tt, yy = envelope(t if not isinstance(y, tuple) else y[0], y if not isinstance(y, tuple) else y[1], n_env)
            ax.plot(tt, yy, *(style or []), label=label, lw=1.0)
        ax.set_ylabel(ylabel)
        if "(log)" in ylabel:                # a residual: on a linear axis it is invisible
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
        if any(lbl for _, lbl, *_ in lines):
            ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def phase(curves, *, title: str, xlabel: str, ylabel: str, figsize=(5.5, 4.5)):
    fig, ax = plt.subplots(figsize=figsize)
    for x, y, label in curves:
        ax.plot(x, y, lw=1.0, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
