"""Counter-based Gaussian generator keyed by (seed, period, channel).

A draw depends only on its key, never on how many samples share a batch, the thread
that runs a sample, or the order of draws: this is what makes sample i of a batch of
10,000 identical to sample i run alone. splitmix64 finaliser + Box-Muller, as in the
shared C reference (``shared/bench/rise_reference.c``).
"""
import math

import numpy as np
from numba import njit

_C1 = np.uint64(0xBF58476D1CE4E5B9)
_C2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TWO_PI = 2.0 * math.pi
_INV53 = 1.0 / 9007199254740992.0


@njit(inline="always", cache=True)
def mix64(z):
    z = (z ^ (z >> _S30)) * _C1
    z = (z ^ (z >> _S27)) * _C2
    return z ^ (z >> _S31)


@njit(inline="always", cache=True)
def _u01(h):
    # uniform in (0, 1] from the top 53 bits
    return (float(h >> _S11) + 1.0) * _INV53


@njit(cache=True)
def normals(seed, k, out):
    """Fill ``out`` with independent N(0, 1) draws for sample seed ``seed`` at period ``k``."""
    base = mix64(np.uint64(seed) ^ mix64(np.uint64(k) * _GOLDEN + np.uint64(1)))
    n = out.shape[0]
    for p in range((n + 1) // 2):
        a = _u01(mix64(base + np.uint64(2 * p + 1)))
        b = _u01(mix64(base + np.uint64(2 * p + 2)))
        r = math.sqrt(-2.0 * math.log(a))
        th = _TWO_PI * b
        out[2 * p] = r * math.cos(th)
        if 2 * p + 1 < n:
            out[2 * p + 1] = r * math.sin(th)


def derive_seeds(root: int, n: int) -> np.ndarray:
    """Per-sample seeds for a batch, derived from one root seed (recorded with the result)."""
    root = int(root) & 0xFFFFFFFFFFFFFFFF
    idx = np.arange(1, n + 1, dtype=np.uint64)
    with np.errstate(over="ignore"):
        return _mix64_np(np.uint64(root) ^ _mix64_np(idx * _GOLDEN))


def _mix64_np(z):
    z = np.asarray(z, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = (z ^ (z >> _S30)) * _C1
        z = (z ^ (z >> _S27)) * _C2
        return z ^ (z >> _S31)
