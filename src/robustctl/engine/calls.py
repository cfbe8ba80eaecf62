"""Entry points that call one component's functions from Python (step API, ``Plant.rhs``, ...).

Compiled by :mod:`robustctl.engine.kernels` like :mod:`.loop`, with the slots bound to one
component's functions; parameters arrive as the one-element record array of
:meth:`robustctl.component.Declared.pack`. :func:`tabulate` evaluates a reference on the period
grid of a run for every kernel (the reference's own kernel: cached once per reference, shared by
every plant and law it is run with).
"""
import numpy as np

from robustctl.engine.contract import TEMPLATE as SLOTS  # noqa: E402 (the slot block below binds them)
JIT = {"call_deriv": {}, "call_output": {}, "call_init": {}, "call_step": {}, "call_ref": {}, "call_dist": {}, "call_act": {}, "tabulate": {}}

# <slots> the builder replaces this block with the component functions
plant_deriv = plant_output = ctrl_init = ctrl_step = ref_eval = dist_eval = act_eval = None
# </slots>


def call_deriv(t, x, u, d, P, dx):
    plant_deriv(t, x, u, d, P[0], dx)


def call_output(t, x, u, P, y):
    plant_output(t, x, u, P[0], y)


def call_init(t, y, r, C, z):
    ctrl_init(t, y, r, C[0], z)


def call_step(t, Ts, y, r, C, z, u, znew):
    ctrl_step(t, Ts, y, r, C[0], z, u, znew)


def call_ref(t, P, out):
    ref_eval(t, P[0], out)


def call_dist(t, x, P, out):
    dist_eval(t, x, P[0], out)


def call_act(u, P, v):
    act_eval(u, P[0], v)


def tabulate(R, cfg):
    """The reference (one record ``R``, shared by all samples) on the period grid (nsteps + 1, nr) of
    ``cfg`` (:class:`robustctl.engine.loop.Config`)."""
    rtab = np.empty((cfg.nsteps + 1, cfg.nr))
    for k in range(cfg.nsteps + 1):
        ref_eval(cfg.t0 + k * cfg.Ts, R[0], rtab[k])
    return rtab
