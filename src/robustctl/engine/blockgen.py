"""The blocked kernel's time loop, generated per combination (the ``run_blocks`` of :mod:`.blocked`).

The closed loop is the one of :mod:`.loop` (same order of operations, so the same bits per sample
as the blocked kernel has always given), written out for one combination of component classes,
record layouts and integration tableau, so that everything a loop over run-time sizes would look up
is a constant in the generated code:

* the sizes (nx, nu, nz, nd), the lanes of a block (``W``) and the tableau's coefficients;
* every per-sample quantity of a block lives in **one** flat float buffer ``S`` (and one int
  buffer ``Si``), rows of 32 lanes at constant offsets: the parameter tables, the state, the RK
  stages, the commands. LLVM then sees one base pointer and constant distances, so it proves
  the rows apart and vectorises every loop over the lanes without run-time overlap checks;
* the lane functions of :mod:`.lanes` (one lane ``_rc_j`` each) are inlined into a few loops over
  all 32 lanes per period: the controller tick, then the limits, the rate limit and the actuator
  (a loop of their own: the conditional update of the peak is a masked store on AVX2, and sharing
  the law's loop cost that loop 6-8 % on the AMD machine of session 7), and one loop per plant
  substep holding every RK stage (disturbance, derivative, stage sums) and the update, so a lane's
  values stay in registers from stage to stage;
* a block of fewer than 32 samples fills its spare lanes with copies of its last sample (same
  parameters, state and seed: the same arithmetic, so nothing new can raise a flag); only the
  first ``nb`` lanes are written out.

What stays a run-time value is what varies from run to run without changing the code's shape:
Ts, the horizon, the substeps, the sensor delay and noise, the limits, the record interval.
"""
from __future__ import annotations

from dataclasses import dataclass

#: lanes per block: 32 keeps a block's buffer (about 40 KB for the Chapter 4 loop) in the 48 KB L1 data
#: cache; 64 (twice that) ran the same loop at 0.37-0.54 of the C yardstick against 0.56-0.69 with
#: noise off, 0.54-0.71 against 0.76-0.81 with noise on (benchmarks/bench_ch4.py, back to back); 16
#: was slower again (loop overhead)
W = 32


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge-Kutta tableau (rows of A, weights b, nodes c) as exact floats."""
    A: tuple
    b: tuple
    c: tuple

    @classmethod
    def of(cls, TA, TB, TC) -> "Tableau":
        return cls(tuple(tuple(float(v) for v in row) for row in TA), tuple(float(v) for v in TB),
                   tuple(float(v) for v in TC))


def _f(v: float) -> str:
    return repr(float(v))              # round-trips exactly


class _Rows:
    def __init__(self):
        self.n = 0
        self.at: dict[str, tuple[int, int]] = {}

    def add(self, name: str, rows: int) -> None:
        self.at[name] = (self.n, rows)
        self.n += rows

    def view(self, buf: str, name: str) -> str:
        a, n = self.at[name]
        return f"{name} = {buf}[{a * W}:{(a + n) * W}]"


def _rows(ind: str, n: int, line, var: str = "j") -> list:
    """Lines (indented ``ind``) of ``line(o, j)`` for rows j = 0 .. n-1 at offsets o = j * W, as one loop
    over the rows (``for j in range(n)``, the counter named ``var``) where n > 1. LLVM unrolls the short row
    loop before it vectorises the loop over the lanes around it (the same machine code as the rows written
    out one by one), and numba types and lowers one statement instead of n: the generated loop's share of a
    first compile."""
    if n > 1:
        return [f"{ind}for {var} in range({n}):", f"{ind}    " + line(f"{var} * {W}", var)]
    return [ind + line(str(j * W), str(j)) for j in range(n)]


def _stop(ind: str, status: str, t_fail: str, kill: list) -> list:
    """Lines (indented ``ind``) that stop lane l of the slow-path loop over its rows, then ``break``:
    a lane already stopped that went on diverging is only zeroed again; a live one gets its status
    and time (written for real samples only), is zeroed and counted out."""
    return [f"{ind}if not alive[l]:            # a stopped lane that went on diverging: zero it again",
            *[f"{ind}    {k}" for k in kill], f"{ind}    break",
            f"{ind}if l < nb:", f"{ind}    out.status[i0 + l] = {status}", f"{ind}    out.t_fail[i0 + l] = {t_fail}",
            *[f"{ind}{k}" for k in kill], f"{ind}n_alive -= 1", f"{ind}break"]


def source(sizes: dict, tableau: Tableau, nF: dict, nI: dict, recips: dict, small: tuple = ()) -> str:
    """Python source of ``run_blocks(tab, X0, seeds, cfg, rtab, out, check, flagged, b0, b1)`` for these sizes,
    tableau and parameter-table rows (``nF[root]``, ``nI[root]`` for roots p, c, q, a), with the
    reciprocal rows ``recips[root]`` (float-table offsets, see :func:`.lanes.generate`).

    ``small``: the slots ("plant_deriv", "ctrl_step") that also have a ``small_<slot>`` form (sin and cos
    for arguments within +-3 rad, see :func:`.vmath.vcos_small`). A block tries that form first: the
    law's loop, or a whole plant substep (its state saved first); if it raised the range flags the
    same loop runs again with ``lane_<slot>`` (the substep from the saved state), and the block keeps
    the full form until one of its lanes stops. Both forms give the same bits where both are defined,
    so a sample's result does not depend on which ran."""
    nx, nu, nz, nd = sizes["nx"], sizes["nu"], sizes["nz"], sizes["nd"]
    ns = len(tableau.b)
    R, Ri = _Rows(), _Rows()
    sp, sc = "plant_deriv" in small, "ctrl_step" in small
    for name, n in (("x", nx), ("y", nx), ("mn", nx), ("xs", nx)) + ((("xk", nx),) if sp else ()):
        R.add(name, n)
    for s in range(ns):
        R.add(f"K{s}", nx)
    for name, n in (("z", nz), ("znew", nz), ("u", nu), ("ulim", nu), ("uprev", nu), ("v", nu), ("peak", nu),
                    ("dn", nd), ("dd", nd), ("d", nd)):
        R.add(name, n)
    for r in "pcqa":
        R.add(f"F{r}", nF[r])
        R.add(f"R{r}", max(len(recips.get(r, ())), 1))
        Ri.add(f"I{r}", nI[r])
    # lane l stops: it is marked, its state x, controller state z and delayed measurements zeroed
    kill = (["alive[l] = False"] + _rows("", nx, lambda o, j: f"x[{o} + l] = 0.0", "kj")
            + _rows("", nz, lambda o, j: f"z[{o} + l] = 0.0", "kj")
            + [f"for kj in range((delay + 1) * {nx}):", f"    ybuf[kj * {W} + l] = 0.0"])
    L = []              # the body for block b, at the indentation of a function body (indented once more below)
    e = L.append
    e(f"    i0 = b * {W}")
    e(f"    nb = min({W}, N - i0)")
    e("    delay, Ts, nsub = cfg.delay, cfg.Ts, cfg.nsub")
    e("    t0, nsteps, rec_every, noise_every, div_lim = cfg.t0, cfg.nsteps, cfg.rec_every, cfg.noise_every, cfg.div_lim")
    e("    noise_std, meas_std, umin, umax, rate = cfg.noise_std, cfg.meas_std, cfg.umin, cfg.umax, cfg.rate")
    e("    nr = rtab.shape[1]")
    e(f"    S = _zeros64({max(R.n, 1) * W}, _F64)")
    e(f"    Si = _zeros64({max(Ri.n, 1) * W}, _I64)")
    for name in R.at:
        e("    " + R.view("S", name))
    for name in Ri.at:
        e("    " + Ri.view("Si", name))
    for r in "pcqa":
        for T in "FI":          # the table's rows into the block's: lane l holds sample i0 + l, a spare lane the last
            e(f"    for f in range(tab.{T}_{r}.shape[0]):")
            e(f"        for l in range({W}):")
            e(f"            {T}{r}[f * {W} + l] = tab.{T}_{r}[f, 0 if tab.{T}_{r}.shape[1] == 1 else i0 + min(l, nb - 1)]")
        for i, off in enumerate(recips.get(r, ())):      # 1 / field, once per block (x / field -> x * this)
            e(f"    for l in range({W}):")
            e(f"        R{r}[{i * W} + l] = 1.0 / F{r}[{off * W} + l]")
    e(f"    sd = _zeros64({W}, _U64)")
    e(f"    msd = _zeros64({W}, _U64)")
    e(f"    for l in range({W}):")
    e("        li = i0 + min(l, nb - 1)")
    e("        sd[l] = seeds[li]")
    e("        msd[l] = seeds[li] ^ _MSEED")
    L.extend(_rows(" " * 8, nx, lambda o, j: f"x[{o} + l] = X0[li, {j}]"))
    e(f"    ybuf = _zeros64((delay + 1) * {nx * W}, _F64)")
    e("    alive = _all_alive()")
    e(f"    n_alive = {W}")
    e("    any_dnoise = any_positive(noise_std)")
    e("    any_mnoise = any_positive(meas_std)")
    e("    any_rate = any_finite_rate(rate)")
    e("    h = Ts / nsub")
    for s in range(ns):
        for q in range(s):
            if tableau.A[s][q] != 0.0:
                e(f"    a{s}_{q} = h * {_f(tableau.A[s][q])}")
    for j in range(nx):
        e(f"    ms{j} = meas_std[{j}]")
    for j in range(nu):
        e(f"    lo{j}, hi{j} = umin[{j}], umax[{j}]")
        e(f"    du{j} = rate[{j}] * Ts                          # the rate limit's step (inf: none)")
    e("    rec = 0")
    e("    stopped = False")
    if small:
        e("    full = False                                     # the small forms first")
    e("    fp_flag_clear()")
    e("    for k in range(nsteps + 1):")
    e("        t = t0 + k * Ts")
    e("        # ---- measurement: y_k = x_k + noise, seen after `delay` periods ----")
    e("        if any_mnoise:")
    e(f"            for l in range({W}):")
    e(f"                _lane_normals(msd[l], k, mn, {nx}, l)")
    e("        if delay == 0 and not any_mnoise:")
    e(f"            for l in range({W}):")
    L.extend(_rows(" " * 16, nx, lambda o, j: f"y[{o} + l] = x[{o} + l]"))
    e("        elif delay == 0:")
    e(f"            for l in range({W}):")
    for j in range(nx):
        e(f"                y[{j * W} + l] = x[{j * W} + l] + ms{j} * mn[{j * W} + l]")
    e("        else:")
    e(f"            so = (k % (delay + 1)) * {nx * W}")
    e(f"            si = ((k - delay) % (delay + 1) if k >= delay else 0) * {nx * W}")
    e(f"            for l in range({W}):")
    for j in range(nx):
        e(f"                ybuf[so + {j * W} + l] = x[{j * W} + l] + ms{j} * mn[{j * W} + l]")
    e(f"            for l in range({W}):")
    L.extend(_rows(" " * 16, nx, lambda o, j: f"y[{o} + l] = ybuf[si + {o} + l]"))
    e("        r = rtab[k]")
    e("        # ---- controller tick, limits ----")
    e("        if k == 0:")
    e("            fp_flag_clear()")
    e(f"            for l in range({W}):")
    e("                lane_ctrl_init(t, y, r, z, Fc, Ic, Rc, l)")
    e("            if fp_flag_clear() and check:")
    e("                stopped = True")
    e("                break")
    e("        rl = any_rate and k > 0")
    # the rate limit's step this period: inf where it does not apply (k = 0, no rate), which leaves every
    # command as it is (min(max(u, up - inf), up + inf) is u for every u and up, inf and nan included), so the
    # lane loop has no select on a scalar flag (gcc vectorises none)
    for j in range(nu):
        e(f"        dk{j} = du{j} if rl else math.inf")
    e("        fp_flag_clear()")
    if sc:                                 # the small form; again with the full one where it flagged
        e("        if not full:")
        e(f"            for l in range({W}):")
        e("                small_ctrl_step(t, Ts, y, r, z, u, znew, Fc, Ic, Rc, l)")
        e("            if fp_flag_clear():")
        e("                full = True")
        e("        if full:")
        e(f"            for l in range({W}):")
        e("                lane_ctrl_step(t, Ts, y, r, z, u, znew, Fc, Ic, Rc, l)")
    else:
        e(f"        for l in range({W}):")   # the law; then, in a loop of their own, its limits and the actuator
        e("            lane_ctrl_step(t, Ts, y, r, z, u, znew, Fc, Ic, Rc, l)")
        L.extend(_rows(" " * 12, nz, lambda o, j: f"z[{o} + l] = znew[{o} + l]"))
    e(f"        for l in range({W}):")
    if sc:
        L.extend(_rows(" " * 12, nz, lambda o, j: f"z[{o} + l] = znew[{o} + l]"))
    e("            al = alive[l]")
    for j in range(nu):
        e(f"            uj = u[{j * W} + l]")
        e("            a = abs(uj)")
        e(f"            if al and (a > peak[{j * W} + l] or not (a == a)):")
        e(f"                peak[{j * W} + l] = a")
        e(f"            uj = min(max(uj, lo{j}), hi{j})")
        e(f"            up = uprev[{j * W} + l]")
        e(f"            uj = min(max(uj, up - dk{j}), up + dk{j})")
        e(f"            ulim[{j * W} + l] = uj")
        e(f"            uprev[{j * W} + l] = uj")
    e("            lane_act_eval(ulim, v, Fa, Ia, Ra, l)")
    e("        if fp_flag_clear() and check:")
    e("            stopped = True")
    e("            break")
    e("        # ---- record (state at t_k, command held over [t_k, t_k+1), controller state after the tick) ----")
    e("        if k % rec_every == 0:")
    e("            for l in range(nb):")
    e("                if alive[l]:")
    e("                    i = i0 + l")
    L.extend(_rows(" " * 20, nx, lambda o, j: f"out.x[i, rec, {j}] = x[{o} + l]"))
    L.extend(_rows(" " * 20, nu, lambda o, j: f"out.u[i, rec, {j}] = ulim[{o} + l]"))
    L.extend(_rows(" " * 20, nu, lambda o, j: f"out.v[i, rec, {j}] = v[{o} + l]"))
    e("                    for j in range(nr):")
    e("                        out.r[i, rec, j] = r[j]")
    L.extend(_rows(" " * 20, nz, lambda o, j: f"out.z[i, rec, {j}] = z[{o} + l]"))
    e("            rec += 1")
    e("        nbad = 0")
    e(f"        for l in range({W}):")
    L.extend(_rows(" " * 12, nu, lambda o, j: f"nbad += 0 if abs(v[{o} + l]) < math.inf else 1"))
    e("        if nbad > 0:")
    e(f"            for l in range({W}):")
    e(f"                for j in range({nu}):")
    e(f"                    if not math.isfinite(v[j * {W} + l]):")
    L.extend(_stop(" " * 24, "Status.NONFINITE", "t", kill))
    e("            if n_alive == 0:")
    e("                break")
    if small:
        e("            full = False                             # a lane stopped: the small forms again")
    e("        if k == nsteps:")
    e("            break")
    e("        # ---- disturbance noise, held over `noise_every` periods ----")
    e("        if any_dnoise and k % noise_every == 0:")
    e("            kn = k // noise_every")
    e(f"            for l in range({W}):")
    e(f"                _lane_normals(sd[l], kn, dn, {nd}, l)")
    for j in range(nd):
        e(f"            s{j} = noise_std[{j}]")
    e(f"            for l in range({W}):")
    for j in range(nd):
        e(f"                dn[{j * W} + l] *= s{j}")
    if nd == 0:
        e("                pass")
    e("        # ---- plant: nsub explicit RK substeps with v held (zero-order hold) ----")
    e("        for m in range(nsub):")
    e("            tm = t + m * h")
    for s in range(ns):
        e(f"            ts{s} = tm + {_f(tableau.c[s])} * h")
    e("            fp_flag_clear()")

    def substep(ind: str, deriv: str, save: bool) -> None:
        e(f"{ind}for l in range({W}):")
        if save:
            L.extend(_rows(ind + "    ", nx, lambda o, j: f"xk[{o} + l] = x[{o} + l]"))
        for s in range(ns):          # x + a_s0 K0 + ... (nonzero a only)
            nz_a = [q for q in range(s) if tableau.A[s][q] != 0.0]
            L.extend(_rows(ind + "    ", nx, lambda o, j: f"xs[{o} + l] = x[{o} + l]"
                           + "".join(f" + a{s}_{q} * K{q}[{o} + l]" for q in nz_a)))
            e(f"{ind}    lane_dist_eval(ts{s}, xs, dd, Fq, Iq, Rq, l)")
            L.extend(_rows(ind + "    ", nd, lambda o, j: f"d[{o} + l] = dd[{o} + l] + dn[{o} + l]"))
            e(f"{ind}    {deriv}(ts{s}, xs, v, d, K{s}, Fp, Ip, Rp, l)")
        nz_b = [s for s in range(ns) if tableau.b[s] != 0.0]    # x + h (b0 K0 + b1 K1 + ...), nonzero b only
        L.extend(_rows(ind + "    ", nx, lambda o, j: f"x[{o} + l] += h * ("
                       + (" + ".join(f"{_f(tableau.b[s])} * K{s}[{o} + l]" for s in nz_b) or "0.0") + ")"))
    if sp:                                 # the small form from a saved state; again with the full one where it flagged
        e("            if not full:")
        substep(" " * 16, "small_plant_deriv", True)
        e("                if fp_flag_clear():")
        e("                    full = True")
        e(f"                    for l in range({W}):")
        L.extend(_rows(" " * 24, nx, lambda o, j: f"x[{o} + l] = xk[{o} + l]"))
        e("            if full:")
        substep(" " * 16, "lane_plant_deriv", False)
    else:
        substep(" " * 12, "lane_plant_deriv", False)
    e("            if fp_flag_clear() and check:")
    e("                stopped = True")
    e("                break")
    e("        if stopped:")
    e("            break")
    e("        # ---- status ----")
    e("        nbad = 0")
    e(f"        for l in range({W}):")
    L.extend(_rows(" " * 12, nx, lambda o, j: f"nbad += 0 if abs(x[{o} + l]) <= div_lim else 1"))
    e("        if nbad > 0:")
    e(f"            for l in range({W}):")
    e(f"                for j in range({nx}):")
    e(f"                    xj = x[j * {W} + l]")
    e("                    if not math.isfinite(xj):")
    e("                        st = Status.NONFINITE")
    e("                    elif abs(xj) > div_lim:")
    e("                        st = Status.DIVERGED")
    e("                    else:")
    e("                        continue")
    L.extend(_stop(" " * 20, "st", "t + Ts", kill))
    e("            if n_alive == 0:")
    e("                break")
    if small:
        e("            full = False                             # a lane stopped: the small forms again")
    e("    flagged[b] = stopped")
    e("    if stopped:")
    e("        continue")
    e("    for l in range(nb):")
    L.extend(_rows(" " * 8, nu, lambda o, j: f"out.u_peak[i0 + l, {j}] = peak[{o} + l]"))
    head = ["def run_blocks(tab, X0, seeds, cfg, rtab, out, check, flagged, b0, b1):",
            f'    """Blocks ``b0 .. b1 - 1`` of the batch (block b: samples b * {W} .. min(N, (b + 1) * {W}) - 1);',
            "    flagged[b]: block b stopped on the range flags (with ``check``). Generated for "
            f"nx={nx}, nu={nu}, nz={nz}, nd={nd},",
            f'    a {ns}-stage tableau; see robustctl.engine.blockgen."""',
            "    N = X0.shape[0]",
            "    for b in range(b0, b1):"]
    return "\n".join(head + ["    " + line for line in L]) + "\n"
