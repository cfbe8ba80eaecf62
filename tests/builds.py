"""Shared by the tests of the C builds (test_cloop.py, test_cblocked.py): the same run on a kernel's C build and
its numba build, and their comparison bit for bit."""
import numpy as np

import robustctl as rc

FIELDS = ("x", "u", "v", "r", "z", "u_peak", "status", "t_fail")
#: the variable that makes each kernel use its numba build
NUMBA_ENV = {"scalar": "ROBUSTCTL_SCALAR", "blocked": "ROBUSTCTL_BLOCKED"}


def both(monkeypatch, kernel, *args, **kw):
    """(C build, numba build) of the same run on ``kernel``."""
    env = NUMBA_ENV[kernel]
    monkeypatch.delenv(env, raising=False)
    c = rc.simulate(*args, kernel=kernel, **kw)
    monkeypatch.setenv(env, "numba")
    n = rc.simulate(*args, kernel=kernel, **kw)
    monkeypatch.delenv(env)
    return c, n


def same(a, b):
    """Every record, status, failure time, output and rerun count of ``a`` is ``b``'s, NaNs included."""
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    if a.y is not None:
        assert np.array_equal(a.y, b.y, equal_nan=True)
    assert a.info["reruns"] == b.info["reruns"]
