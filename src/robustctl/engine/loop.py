"""The closed-loop time loop: the one place in robustctl that advances time.

An ordinary module: :mod:`robustctl.engine.kernels` compiles it once per combination of
component functions, with the *slots* below bound to those functions (it copies this file
with the slot block replaced, so numba can cache the machine code on disk, or builds it in
memory for functions with no file of their own). Imported as it is, the slots are unbound.

Per sample ``i`` (ranges of samples on threads; no state is shared between samples):
for period k = 0..nsteps: measure y_k = h(t_k, x_k, v_{k-1}) (the plant's ``output``: the full state
x_k unless the plant declares outputs; v_{k-1} the plant input held over the last period, zero at
k = 0) with noise and delay, read the reference, run the
controller, apply limits and the actuator, record every ``rec_every`` periods, then hold
the plant input and advance the plant ``nsub`` explicit Runge-Kutta substeps. The status
of a sample becomes DIVERGED or NONFINITE at the first period whose state leaves the
divergence bound or stops being finite, and RAISED where a component raises (a division by zero
under Python's error model: at t_k where the measurement, the tick or the actuator raised, at
t_k + Ts where the plant or the disturbance did); that sample stops there, its remaining records
stay NaN, and the other samples continue.
"""
import math
from collections import namedtuple

import numpy as np
from robustctl.engine.contract import TEMPLATE
from robustctl.engine.result import Status
from robustctl.engine.rng import normals

#: the component functions a kernel binds (see :mod:`robustctl.engine.kernels`), from the one slot table
SLOTS = TEMPLATE
#: numba options of the functions the builder compiles (``run_range`` the entry, called from Python)
_INLINE = {"inline": "always", "no_cpython_wrapper": True}
#: ``sample`` and ``advance_one`` are called, not inlined: a call of more than 30 arguments is a star-args call in
#: Python 3.11's bytecode, which numba's inliner refuses (one call per sample costs nothing)
_CALLED = {"no_cpython_wrapper": True}
JIT = {"any_positive": _INLINE, "sample": _CALLED, "measure": _INLINE, "command": _INLINE, "all_finite": _INLINE,
       "hold_noise": _INLINE, "integrate": _INLINE, "state_status": _INLINE, "observe_one": _INLINE,
       "advance_one": _CALLED, "run_range": {"nogil": True}, "observe_range": {"nogil": True}, "advance_range": {"nogil": True}}

#: Everything about a run that is the same for all samples. Arrays are float64 and C-contiguous.
Config = namedtuple("Config", [
    "t0", "Ts", "nsteps", "nsub", "rec_every", "delay",      # time grid, substeps, decimation, sensor delay
    "noise_std", "noise_every", "meas_std",                  # disturbance noise (nd,), hold, sensor noise (nx,)
    "umin", "umax", "rate", "div_lim",                       # command limits (nu,), divergence bound
    "TA", "TB", "TC",                                        # Butcher tableau
    "nu", "nz", "nr", "nd"])
#: Per-sample outputs, written in place: records (N, nt, n) NaN-filled (``y``: the plant output, (N, nt, 0) for a
#: full-state plant), status (N,) int8, t_fail (N,), u_peak (N, nu)
Outputs = namedtuple("Outputs", ["x", "u", "v", "r", "z", "status", "t_fail", "u_peak", "y"])

# <slots> the builder replaces this block with the component functions
plant_deriv = plant_output = ctrl_init = ctrl_step = ref_eval = dist_eval = act_eval = None
# </slots>


def _zeros(n):
    """Zeros, n of them (an engine function: numba's array allocation compiled once per machine, not in every
    kernel; the loop writes every element it reads)."""
    return np.zeros(n)


def _zeros2(m, n):
    """Zeros, m rows of n."""
    return np.zeros((m, n))


def any_finite_rate(rate):
    """Some command has a finite rate limit (an engine function: the three loops' one test)."""
    for j in range(rate.shape[0]):
        if rate[j] < np.inf:
            return True
    return False


def any_positive(a):
    for j in range(a.shape[0]):
        if a[j] > 0.0:
            return True
    return False


def run_range(P, C, Q, AP, X0, seeds, cfg, rtab, out, i0, i1):
    """Samples ``i0 .. i1 - 1`` of the batch, one after another, without the GIL: parameter records P
    (plant), C (controller), Q (disturbance), AP (actuator), each of length 1 (shared) or N; the
    reference tabulated on the period grid ``rtab`` (nsteps + 1, nr). The engine runs ranges of one
    batch on several threads (:func:`robustctl.engine.simulate`), one compile serving any batch size
    and thread count; a sample's bits do not depend on its range. Each sample runs :func:`sample` (inlined
    here; the C build translates that same function, so the closed loop is written once)."""
    zero = np.int64(0)
    nx = X0.shape[1]
    nu, nz, nr, nd = cfg.nu, cfg.nz, cfg.nr, cfg.nd
    delay = cfg.delay
    out_x, out_u, out_v, out_r, out_z, out_y = out.x, out.u, out.v, out.r, out.z, out.y
    ny = cfg.meas_std.shape[0]
    status, t_fail, u_peak = out.status, out.t_fail, out.u_peak
    ns = cfg.TB.shape[0]
    any_dnoise = any_positive(cfg.noise_std)
    any_mnoise = any_positive(cfg.meas_std)
    any_rate = any_finite_rate(cfg.rate)
    h = cfg.Ts / cfg.nsub
    tf = _zeros(1)
    for i in range(i0, i1):
        # ---- sample i: its records, its state, from k = 0 ----
        p = P[i if P.shape[0] > 1 else zero]
        c = C[i if C.shape[0] > 1 else zero]
        q = Q[i if Q.shape[0] > 1 else zero]
        ap = AP[i if AP.shape[0] > 1 else zero]
        x = X0[i].copy()
        xs, K, ybuf = _zeros(nx), _zeros2(ns, nx), _zeros2(delay + 1, ny)      # stage state, stages, delay line
        y, yo, mnoise, r = _zeros(ny), _zeros(ny), _zeros(ny), _zeros(nr)
        z, znew, u, ulim, uprev, v = _zeros(nz), _zeros(nz), _zeros(nu), _zeros(nu), _zeros(nu), _zeros(nu)
        dn, dd, d = _zeros(nd), _zeros(nd), _zeros(nd)
        code = sample(cfg.t0, cfg.Ts, h, cfg.nsteps, cfg.nsub, cfg.rec_every, delay, cfg.noise_every, cfg.div_lim,
                      cfg.TA, cfg.TB, cfg.TC, cfg.noise_std, cfg.meas_std, cfg.umin, cfg.umax, cfg.rate,
                      any_dnoise, any_mnoise, any_rate, rtab, p, c, q, ap, seeds[i], x, xs, K, ybuf, y, yo, mnoise, r, z, znew, u, ulim, uprev, v, dn, dd, d,
                      out_x[i], out_u[i], out_v[i], out_r[i], out_z[i], out_y[i], u_peak[i], tf)
        if code != Status.OK:
            status[i] = code
            t_fail[i] = tf[0]


def sample(t0, Ts, h, nsteps, nsub, rec_every, delay, noise_every, div_lim, TA, TB, TC,
           noise_std, meas_std, umin, umax, rate, any_dnoise, any_mnoise, any_rate, rtab,
           p, c, q, ap, seed, x, xs, K, ybuf, y, yo, mnoise, r, z, znew, u, ulim, uprev, v, dn, dd, d,
           rx, ru, rv, rr, rz, ry, upeak, tf):
    """One sample from period 0: state ``x`` (its initial value, advanced in place), its work vectors and delay
    line (zeros), its records ``rx`` ... ``ry`` (nt, n; NaN-filled) and peak command ``upeak``. Returns its
    status; ``tf[0]`` the time of a failure. The C loop (:mod:`.cloop`) runs this function translated."""
    nx, nu, nz, nr, nyrec = x.shape[0], u.shape[0], z.shape[0], r.shape[0], ry.shape[1]
    rec = 0
    for k in range(nsteps + 1):
        t = t0 + k * Ts
        advancing = False
        try:
            # ---- measurement: y_k = h(t_k, x_k, v_{k-1}) + noise, seen after `delay` periods ----
            measure(t, k, x, v, p, seed, meas_std, any_mnoise, delay, ybuf, mnoise, yo, y)
            for j in range(nr):
                r[j] = rtab[k, j]
            # ---- controller tick ----
            if k == 0:
                ctrl_init(t, y, r, c, z)
            ctrl_step(t, Ts, y, r, c, z, u, znew)
            for j in range(nz):
                z[j] = znew[j]
            for j in range(nu):
                a = abs(u[j])
                if a > upeak[j] or not (a == a):
                    upeak[j] = a
            command(u, k, Ts, umin, umax, rate, any_rate, ap, uprev, ulim, v)
            # ---- record (state at t_k, command held over [t_k, t_k+1), controller state after the tick) ----
            if k % rec_every == 0:
                for j in range(nx):
                    rx[rec, j] = x[j]
                for j in range(nu):
                    ru[rec, j] = ulim[j]
                    rv[rec, j] = v[j]
                for j in range(nr):
                    rr[rec, j] = r[j]
                for j in range(nz):
                    rz[rec, j] = z[j]
                for j in range(nyrec):
                    ry[rec, j] = yo[j]
                rec += 1
            if not all_finite(v):
                tf[0] = t
                return Status.NONFINITE            # the sample stops here
            if k == nsteps:
                return Status.OK
            # ---- disturbance noise, held over `noise_every` periods; the plant over one period ----
            hold_noise(seed, k, noise_every, noise_std, any_dnoise, dn)
            advancing = True
            integrate(t, x, v, p, q, dn, h, nsub, TA, TB, TC, xs, K, dd, d)
        except Exception:                          # noqa: BLE001 (numba catches no narrower class)
            # a component raised (a division by zero: Python's error model): the sample stops here, at the
            # period whose tick raised (t) or whose state the plant could not reach (t + Ts)
            tf[0] = t + Ts if advancing else t
            return Status.RAISED
        # ---- status ----
        code = state_status(x, div_lim)
        if code != Status.OK:
            tf[0] = t + Ts
            return code
    return Status.OK


# ---- one period's pieces: the closed loop below inlines them, and the open-loop step entries
# (:func:`observe_range`, :func:`advance_range`: the plant advanced by a command from outside, the Gymnasium
# environment's engine) call the same ones, so both integrate the same plant the same way ----
def measure(t, k, x, v, p, seed, meas_std, any_mnoise, delay, ybuf, mnoise, yo, y):
    """y_k = h(t_k, x_k, v_{k-1}) + sensor noise into the delay line ``ybuf``; ``y`` what is seen after
    ``delay`` periods (``yo`` the noise-free output)."""
    ny = meas_std.shape[0]
    if any_mnoise:
        normals(seed ^ np.uint64(0x5DEECE66D), k, mnoise)
    slot = k % (delay + 1)
    plant_output(t, x, v, p, yo)
    for j in range(ny):
        ybuf[slot, j] = yo[j] + meas_std[j] * mnoise[j]
    src = (k + 1) % (delay + 1) if k >= delay else 0        # the slot of period k - delay (mod delay + 1)
    for j in range(ny):
        y[j] = ybuf[src, j]


def command(u, k, Ts, umin, umax, rate, any_rate, ap, uprev, ulim, v):
    """The command ``u`` saturated and rate-limited (``ulim``, ``uprev`` updated) and through the actuator (``v``)."""
    for j in range(u.shape[0]):
        uj = min(max(u[j], umin[j]), umax[j])
        if any_rate and k > 0:
            du = rate[j] * Ts
            uj = min(max(uj, uprev[j] - du), uprev[j] + du)
        ulim[j] = uj
        uprev[j] = uj
    act_eval(ulim, ap, v)


def all_finite(a):
    for j in range(a.shape[0]):
        if not math.isfinite(a[j]):
            return False
    return True


def hold_noise(seed, k, noise_every, noise_std, any_dnoise, dn):
    """The disturbance noise of period ``k`` into ``dn`` (drawn every ``noise_every`` periods, held between)."""
    if any_dnoise and k % noise_every == 0:
        normals(seed, k // noise_every, dn)
        for j in range(dn.shape[0]):
            dn[j] *= noise_std[j]


def integrate(t, x, v, p, q, dn, h, nsub, TA, TB, TC, xs, K, dd, d):
    """The plant over one period from ``t``: ``nsub`` explicit Runge-Kutta substeps of ``h`` with ``v`` held
    (zero-order hold), the disturbance at every stage plus the held noise ``dn``; ``x`` in place."""
    nx, ns, nd = x.shape[0], TB.shape[0], dn.shape[0]
    for m in range(nsub):
        tm = t + m * h
        for s in range(ns):
            for j in range(nx):
                acc = x[j]
                for l in range(s):
                    acc += h * TA[s, l] * K[l, j]
                xs[j] = acc
            ts = tm + TC[s] * h
            dist_eval(ts, xs, q, dd)
            for j in range(nd):
                d[j] = dd[j] + dn[j]
            plant_deriv(ts, xs, v, d, p, K[s])
        for j in range(nx):
            acc = 0.0
            for s in range(ns):
                acc += TB[s] * K[s, j]
            x[j] += h * acc


def state_status(x, div_lim):
    """NONFINITE or DIVERGED (the divergence bound) for state ``x``, else OK."""
    for j in range(x.shape[0]):
        if not math.isfinite(x[j]):
            return Status.NONFINITE
        if abs(x[j]) > div_lim:
            return Status.DIVERGED
    return Status.OK


def observe_range(P, X, V, seeds, steps, cfg, ybuf, Y, status, t_fail, i0, i1):
    """The step API's measurement for samples ``i0 .. i1 - 1`` at their periods ``steps`` (as in
    :func:`run_range`: noise keyed by (seed, period), the delay line ``ybuf`` (N, delay + 1, ny) kept
    between calls); the measurement into ``Y`` (N, ny). A sample whose plant output raises gets NaN there
    and, if it was running, status RAISED at t_k (as in :func:`run_range`)."""
    zero = np.int64(0)
    ny = cfg.meas_std.shape[0]
    any_mnoise = any_positive(cfg.meas_std)
    mnoise, yo = _zeros(ny), _zeros(ny)
    for i in range(i0, i1):
        p = P[i if P.shape[0] > 1 else zero]
        code = observe_one(cfg.t0, cfg.Ts, steps[i], X[i], V[i], p, seeds[i], cfg.meas_std, any_mnoise, cfg.delay,
                           ybuf[i], mnoise, yo, Y[i])
        if code != Status.OK and status[i] == Status.OK:
            status[i] = code
            t_fail[i] = cfg.t0 + steps[i] * cfg.Ts


def observe_one(t0, Ts, k, x, v, p, seed, meas_std, any_mnoise, delay, ybuf, mnoise, yo, y):
    """One sample's measurement at period ``k`` into ``y`` (NaN there and in its slot of the delay line, and
    RAISED returned, where the plant output raises), else OK. The C build (:mod:`.cloop`) runs this function
    translated (its handler defines every output: in C the raising call runs to its end)."""
    t = t0 + k * Ts
    try:
        measure(t, k, x, v, p, seed, meas_std, any_mnoise, delay, ybuf, mnoise, yo, y)
    except Exception:                          # noqa: BLE001 (as in sample)
        slot = k % (delay + 1)
        for j in range(y.shape[0]):
            y[j] = math.nan
            ybuf[slot, j] = math.nan
        return Status.RAISED
    return Status.OK


def advance_range(P, Q, AP, X, U, V, ULIM, UPREV, DN, seeds, steps, cfg, status, t_fail, i0, i1):
    """The step API's period for samples ``i0 .. i1 - 1``: command ``U`` (N, nu) limited (``ULIM``; the rate
    limit from ``UPREV``) and through the actuator (``V``), the held noise ``DN``, the plant integrated over
    one period exactly as :func:`run_range` does, ``steps`` advanced, and ``status``/``t_fail`` set as
    there (a sample already failed is left as it is)."""
    zero = np.int64(0)
    nx = X.shape[1]
    nd = DN.shape[1]
    any_dnoise = any_positive(cfg.noise_std)
    any_rate = any_finite_rate(cfg.rate)
    h = cfg.Ts / cfg.nsub
    ns = cfg.TB.shape[0]
    xs, K, xk = _zeros(nx), _zeros2(ns, nx), _zeros(nx)
    dd, d, tf = _zeros(nd), _zeros(nd), _zeros(2)
    for i in range(i0, i1):
        if status[i] != Status.OK:
            continue
        p = P[i if P.shape[0] > 1 else zero]
        q = Q[i if Q.shape[0] > 1 else zero]
        ap = AP[i if AP.shape[0] > 1 else zero]
        code = advance_one(cfg.t0, cfg.Ts, h, steps[i], cfg.nsub, cfg.noise_every, cfg.div_lim, cfg.TA, cfg.TB,
                           cfg.TC, cfg.noise_std, cfg.umin, cfg.umax, cfg.rate, any_dnoise, any_rate, p, q, ap,
                           seeds[i], X[i], U[i], V[i], ULIM[i], UPREV[i], DN[i], xs, K, xk, dd, d, tf)
        if tf[1] > 0.0:                        # the period was completed
            steps[i] += 1
        if code != Status.OK:
            status[i] = code
            t_fail[i] = tf[0]


def advance_one(t0, Ts, h, k, nsub, noise_every, div_lim, TA, TB, TC, noise_std, umin, umax, rate, any_dnoise,
                any_rate, p, q, ap, seed, x, u, v, ulim, uprev, dn, xs, K, xk, dd, d, tf):
    """One sample's period ``k`` from outside: command ``u`` limited and through the actuator, the plant
    integrated exactly as :func:`sample` does. Returns the status; ``tf[0]`` the time of a failure, ``tf[1]``
    1 where the period was completed (the state is x_{k+1}), else 0 (the state is still x_k; the plant input
    ``v`` NaN where the actuator raised). The C build (:mod:`.cloop`) runs this function translated (its handler
    defines every output: in C the raising call runs to its end)."""
    t = t0 + k * Ts
    tf[1] = 0.0
    advancing = False
    try:
        command(u, k, Ts, umin, umax, rate, any_rate, ap, uprev, ulim, v)
        if not all_finite(v):
            tf[0] = t
            return Status.NONFINITE
        hold_noise(seed, k, noise_every, noise_std, any_dnoise, dn)
        for j in range(x.shape[0]):
            xk[j] = x[j]
        advancing = True
        integrate(t, x, v, p, q, dn, h, nsub, TA, TB, TC, xs, K, dd, d)
    except Exception:                          # noqa: BLE001 (as in sample)
        tf[0] = t + Ts if advancing else t
        if advancing:                          # the sample stays at x_k (not part way through the period)
            for j in range(x.shape[0]):
                x[j] = xk[j]
        else:                                  # the actuator raised: its output is not defined
            for j in range(v.shape[0]):
                v[j] = math.nan
        return Status.RAISED
    tf[1] = 1.0
    code = state_status(x, div_lim)
    if code != Status.OK:
        tf[0] = t + Ts
        return code
    return Status.OK
