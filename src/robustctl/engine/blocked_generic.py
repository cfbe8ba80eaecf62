"""The generic blocked time loop (template of :mod:`.kernels`), for combinations whose components make
arrays (``np.empty(4)`` inside a slot function, as the cart-pole's plant and laws do).

The generated loop of :mod:`.blockgen` inlines every lane function into a few fused loops; an
allocation inlined there keeps the loop scalar and measured 2-3 times slower than this loop, which
calls each slot's loop-form lane function (``lanes_<slot>``, :func:`.lanes.generate` with
``wrap_all``) once per stage over the lanes of a block, on 2-D block arrays with run-time sizes.
Same closed loop and order of operations as :mod:`.loop` and :mod:`.blocked`; the differences from
the scalar loop are those of :mod:`.blocked` (arithmetic cos/sin/log, a stopped sample keeps its
lane, a block that raises the range flags, overflow and invalid operation together, reruns with the
safe lane functions).
"""
import math

import numpy as np
from numba import njit

from robustctl.engine import blocked as _blocked_source, lanes as _lanes_source, rng as _rng_source, \
    vmath as _vmath_source
from robustctl.engine.blocked import _FAST, _INNER, _MSEED, BLOCK, Tables  # noqa: F401 (one definition of each)
from robustctl.engine.loop import any_finite_rate, any_positive
from robustctl.engine.result import Status
from robustctl.engine.rng import _GOLDEN, _TWO_PI, _u01, mix64
from robustctl.engine.vmath import fp_flag_clear, vcos, vlog, vsin, vsincos, vsqrt  # noqa: F401 (generated code)
from robustctl.engine.vmath import vcos_safe, vlog_safe, vsign, vsign_safe, vsin_safe, vsqrt_safe  # noqa: F401 (generated code)

#: no component function is bound directly (the reference is tabulated by its own kernel,
#: :func:`.calls.tabulate`); the lane functions ``lanes_<slot>`` are generated into the kernel module
SLOTS = ()
LANES = ("lanes_plant_deriv", "lanes_ctrl_init", "lanes_ctrl_step", "lanes_dist_eval", "lanes_act_eval")
GENERATED = LANES
#: files whose source the generated functions depend on (part of the cache key)
SOURCES = (_blocked_source, _lanes_source, _rng_source, _vmath_source)
#: decorators of the generated functions: helpers inlined into the lane loop, one function per slot
_rc_njit_inline = njit(forceinline=True, error_model="numpy", _nrt=False, fastmath=_FAST, **_INNER)
_rc_njit_inline_nrt = njit(forceinline=True, error_model="numpy", fastmath=_FAST, **_INNER)
_rc_njit_slot = njit(error_model="numpy", _nrt=False, fastmath=_FAST, **_INNER)
_rc_njit_slot_nrt = njit(error_model="numpy", fastmath=_FAST, **_INNER)
#: numba options of the functions the builder compiles
JIT = {"run_blocks": {"error_model": "numpy", "nogil": True}}

# <slots> the builder replaces this block with the lane functions
lanes_plant_deriv = lanes_ctrl_init = lanes_ctrl_step = lanes_dist_eval = lanes_act_eval = None
# </slots>


def _table(src, i0, nb):
    """Columns i0 .. i0 + nb of a parameter table (or its one shared column) as a flat block table."""
    dst = np.zeros(src.shape[0] * BLOCK, src.dtype)
    shared = src.shape[1] == 1
    for l in range(nb):
        col = 0 if shared else i0 + l
        for f in range(src.shape[0]):
            dst[f * BLOCK + l] = src[f, col]
    return dst


def _rows(n):
    """n rows of BLOCK lanes, zero: the flat array a lane function takes, and its 2-D view for the loop."""
    flat = np.zeros(n * BLOCK)
    return flat, flat.reshape((n, BLOCK))


def _normals(seeds, k, out, nb):
    """rng.normals(seeds[l], k, out[:, l]) for every lane l, with the arithmetic log/cos/sin."""
    kk = mix64(np.uint64(k) * _GOLDEN + np.uint64(1))
    n = out.shape[0]
    for p in range(n // 2):
        c1, c2 = np.uint64(2 * p + 1), np.uint64(2 * p + 2)
        for l in range(nb):
            base = mix64(seeds[l] ^ kk)
            a = _u01(mix64(base + c1))
            b = _u01(mix64(base + c2))
            r = vsqrt(-2.0 * vlog(a))
            s, c = vsincos(_TWO_PI * b)
            out[2 * p, l] = r * c
            out[2 * p + 1, l] = r * s
    if n % 2 == 1:
        c1, c2 = np.uint64(n), np.uint64(n + 1)
        for l in range(nb):
            base = mix64(seeds[l] ^ kk)
            a = _u01(mix64(base + c1))
            b = _u01(mix64(base + c2))
            out[n - 1, l] = vsqrt(-2.0 * vlog(a)) * vsincos(_TWO_PI * b)[1]


def _kill(l, x, z, ybuf, alive):
    alive[l] = False
    for j in range(x.shape[0]):
        x[j, l] = 0.0
    for j in range(z.shape[0]):
        z[j, l] = 0.0
    for s in range(ybuf.shape[0]):
        for j in range(ybuf.shape[1]):
            ybuf[s, j, l] = 0.0


def run_blocks(tab, X0, seeds, cfg, rtab, out, check, flagged, b0, b1):
    """Blocks ``b0 .. b1 - 1`` of the batch (block b: samples b * BLOCK .. min(N, (b + 1) * BLOCK) - 1),
    without the GIL (the engine runs ranges of blocks on threads); flagged[b]: block b stopped on the
    range flags (:func:`.vmath.fp_flag_clear`). One function, the block's time loop written out in
    it: a per-block function called from here would be optimised by LLVM twice, once on its own and
    again inside this one."""
    N, nx = X0.shape[0], X0.shape[1]
    for b in range(b0, b1):
        i0 = b * BLOCK
        nb = min(BLOCK, N - i0)
        nu, nz, nr, nd = cfg.nu, cfg.nz, cfg.nr, cfg.nd
        delay, Ts, nsub = cfg.delay, cfg.Ts, cfg.nsub
        t0, nsteps, rec_every, noise_every, div_lim = cfg.t0, cfg.nsteps, cfg.rec_every, cfg.noise_every, cfg.div_lim
        TA, TB, TC = cfg.TA, cfg.TB, cfg.TC
        noise_std, meas_std, umin, umax, rate = cfg.noise_std, cfg.meas_std, cfg.umin, cfg.umax, cfg.rate
        ns = TB.shape[0]
        W = BLOCK
        # every array a lane function reads or writes is flat (rows of W lanes), with a 2-D view for this loop
        Fp, Ip = _table(tab.F_p, i0, nb), _table(tab.I_p, i0, nb)
        Fc, Ic = _table(tab.F_c, i0, nb), _table(tab.I_c, i0, nb)
        Fq, Iq = _table(tab.F_q, i0, nb), _table(tab.I_q, i0, nb)
        Fa, Ia = _table(tab.F_a, i0, nb), _table(tab.I_a, i0, nb)
        sd = np.empty(W, np.uint64)
        msd = np.empty(W, np.uint64)
        x = np.zeros((nx, W))
        for l in range(nb):
            sd[l] = seeds[i0 + l]
            msd[l] = seeds[i0 + l] ^ _MSEED
            for j in range(nx):
                x[j, l] = X0[i0 + l, j]
        xs_f, xs = _rows(nx)
        K_f = np.zeros(ns * nx * W)
        K = K_f.reshape((ns, nx, W))
        ybuf = np.zeros((delay + 1, nx, W))
        y_f, y = _rows(nx)
        z_f, z = _rows(nz)
        znew_f, znew = _rows(nz)
        u_f, u = _rows(nu)
        ulim_f, ulim = _rows(nu)
        uprev = np.zeros((nu, W))
        v_f, v = _rows(nu)
        dn = np.zeros((nd, W))
        dd_f, dd = _rows(nd)
        d_f, d = _rows(nd)
        mnoise = np.zeros((nx, W))
        peak = np.zeros((nu, W))
        acc = np.zeros(W)
        alive = np.ones(W, np.bool_)
        n_alive = nb
        any_dnoise = any_positive(noise_std)
        any_mnoise = any_positive(meas_std)
        any_rate = any_finite_rate(rate)
        h = Ts / nsub
        rec = 0
        stopped = False
        fp_flag_clear()
        for k in range(nsteps + 1):
            t = t0 + k * Ts
            # ---- measurement: y_k = x_k + noise, seen after `delay` periods ----
            if any_mnoise:
                _normals(msd, k, mnoise, nb)
            slot = k % (delay + 1)
            for j in range(nx):
                ms = meas_std[j]
                for l in range(nb):
                    ybuf[slot, j, l] = x[j, l] + ms * mnoise[j, l]
            src = (k - delay) % (delay + 1) if k >= delay else 0
            for j in range(nx):
                for l in range(nb):
                    y[j, l] = ybuf[src, j, l]
            r = rtab[k]
            # ---- controller tick ----
            if k == 0:
                fp_flag_clear()
                lanes_ctrl_init(t, y_f, r, z_f, Fc, Ic, nb)
                if fp_flag_clear() and check:
                    stopped = True
                    break
            fp_flag_clear()
            lanes_ctrl_step(t, Ts, y_f, r, z_f, u_f, znew_f, Fc, Ic, nb)
            if fp_flag_clear() and check:
                stopped = True
                break
            for j in range(nz):
                for l in range(nb):
                    z[j, l] = znew[j, l]
            for j in range(nu):
                lo, hi = umin[j], umax[j]
                for l in range(nb):
                    a = abs(u[j, l])
                    if alive[l] and (a > peak[j, l] or not (a == a)):
                        peak[j, l] = a
                    ulim[j, l] = min(max(u[j, l], lo), hi)
                if any_rate and k > 0:
                    du = rate[j] * Ts
                    for l in range(nb):
                        ulim[j, l] = min(max(ulim[j, l], uprev[j, l] - du), uprev[j, l] + du)
                for l in range(nb):
                    uprev[j, l] = ulim[j, l]
            fp_flag_clear()
            lanes_act_eval(ulim_f, v_f, Fa, Ia, nb)
            if fp_flag_clear() and check:
                stopped = True
                break
            # ---- record (state at t_k, command held over [t_k, t_k+1), controller state after the tick) ----
            if k % rec_every == 0:
                for l in range(nb):
                    if alive[l]:
                        i = i0 + l
                        for j in range(nx):
                            out.x[i, rec, j] = x[j, l]
                        for j in range(nu):
                            out.u[i, rec, j] = ulim[j, l]
                            out.v[i, rec, j] = v[j, l]
                        for j in range(nr):
                            out.r[i, rec, j] = r[j]
                        for j in range(nz):
                            out.z[i, rec, j] = z[j, l]
                rec += 1
            nbad = 0
            for j in range(nu):
                for l in range(nb):
                    nbad += 0 if abs(v[j, l]) < math.inf else 1
            if nbad > 0:
                for l in range(nb):
                    if alive[l]:
                        for j in range(nu):
                            if not math.isfinite(v[j, l]):
                                out.status[i0 + l] = Status.NONFINITE
                                out.t_fail[i0 + l] = t
                                _kill(l, x, z, ybuf, alive)
                                n_alive -= 1
                                break
                if n_alive == 0:
                    break
            if k == nsteps:
                break
            # ---- disturbance noise, held over `noise_every` periods ----
            if any_dnoise and k % noise_every == 0:
                _normals(sd, k // noise_every, dn, nb)
                for j in range(nd):
                    sj = noise_std[j]
                    for l in range(nb):
                        dn[j, l] *= sj
            # ---- plant: nsub explicit RK substeps with v held (zero-order hold) ----
            for m in range(nsub):
                tm = t + m * h
                for s in range(ns):
                    for j in range(nx):
                        for l in range(nb):
                            xs[j, l] = x[j, l]
                        for q in range(s):
                            a = h * TA[s, q]
                            for l in range(nb):
                                xs[j, l] += a * K[q, j, l]
                    ts = tm + TC[s] * h
                    fp_flag_clear()
                    lanes_dist_eval(ts, xs_f, dd_f, Fq, Iq, nb)
                    if fp_flag_clear() and check:
                        stopped = True
                        break
                    for j in range(nd):
                        for l in range(nb):
                            d[j, l] = dd[j, l] + dn[j, l]
                    Ks = K_f[s * nx * W:(s + 1) * nx * W]
                    fp_flag_clear()
                    lanes_plant_deriv(ts, xs_f, v_f, d_f, Ks, Fp, Ip, nb)
                    if fp_flag_clear() and check:
                        stopped = True
                        break
                if stopped:
                    break
                for j in range(nx):                    # per lane: 0 + TB[0] K[0] + TB[1] K[1] + ..., as loop.py
                    for l in range(nb):
                        acc[l] = 0.0
                    for s in range(ns):
                        tb = TB[s]
                        for l in range(nb):
                            acc[l] += tb * K[s, j, l]
                    for l in range(nb):
                        x[j, l] += h * acc[l]
            if stopped:
                break
            # ---- status ----
            nbad = 0
            for j in range(nx):
                for l in range(nb):
                    nbad += 0 if abs(x[j, l]) <= div_lim else 1
            if nbad > 0:
                for l in range(nb):
                    if alive[l]:
                        for j in range(nx):
                            xj = x[j, l]
                            if not math.isfinite(xj):
                                out.status[i0 + l] = Status.NONFINITE
                            elif abs(xj) > div_lim:
                                out.status[i0 + l] = Status.DIVERGED
                            else:
                                continue
                            out.t_fail[i0 + l] = t + Ts
                            _kill(l, x, z, ybuf, alive)
                            n_alive -= 1
                            break
                if n_alive == 0:
                    break
        flagged[b] = stopped
        if stopped:
            continue
        for l in range(nb):
            for j in range(nu):
                out.u_peak[i0 + l, j] = peak[j, l]
