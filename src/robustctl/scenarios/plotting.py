"""Figure helpers shared by scenarios (matplotlib, headless)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def stacked(t, series, *, title: str, xlabel: str = "time [s]", sharex=True, figsize=None):
    """One axis per entry of ``series``: [(ylabel, [(y, label, style), ...]), ...]. A ylabel that
    contains "(log)" gets a logarithmic axis (plot magnitudes there)."""
    n = len(series)
    fig, axes = plt.subplots(n, 1, sharex=sharex, figsize=figsize or (7, 1.9 * n + 0.8), squeeze=False)
    for ax, (ylabel, lines) in zip(axes[:, 0], series):
        for y, label, *style in lines:
            ax.plot(t if not isinstance(y, tuple) else y[0], y if not isinstance(y, tuple) else y[1],
                    *(style or []), label=label, lw=1.0)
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
