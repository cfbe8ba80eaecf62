"""The sampled-data closed-loop engine (public entry point :func:`simulate`)."""
from __future__ import annotations

import contextlib
import functools
import contextvars
import os
import sys
from collections.abc import Sequence

import numpy as np

from .._validate import as_matrix, choice, fail, finite, fits_in_memory, positive, positive_int
from .._validate import seed as check_seed
from .._validate import seeds as check_seeds
from ..actuators import Actuator, Identity, Limits
from ..controllers.base import Controller
from ..disturbances import GaussianNoise, NoDisturbance
from ..disturbances.base import Disturbance
from ..plants.base import Plant, full_state
from ..references import Zero
from ..references.base import Reference
from ..sensor import Sensor
from . import blocked as _blocked
from . import blockgen, loop
from . import cblocked as _cblocked
from . import cloop as _cloop
from .blockgen import Tableau
from .footprint import check_run
from .kernels import BlockedFallback, KernelBuildError, build, component_calls, component_slots
from .lanes import Layout, Unsupported, allocating, generate
from .linker import boundscheck
from .loop import Config, Outputs
from .result import SimResult, Status
from .rng import derive_seeds
from .tableaus import get_method

#: refuse to allocate more than this for recorded trajectories (bytes)
MAX_RECORD_BYTES = 8 * 2**30


def _as_list(field, value, base):
    items = list(value) if isinstance(value, Sequence) and not isinstance(value, (str, bytes)) else [value]
    if not items:
        fail(field, value, "is empty", f"give one {base.__name__} or one per sample")
    kind = type(items[0])
    for it in items:
        if not isinstance(it, base):
            fail(field, type(it).__name__, f"is not a {base.__name__}", f"pass a robustctl {base.__name__} instance")
        if type(it) is not kind:
            fail(field, type(it).__name__, f"mixes {kind.__name__} and {type(it).__name__} in one batch",
                 "use one class per batch (vary its parameters, not its type)")
    return items


def _stack(field, items):
    """The per-sample parameter records of ``items`` as one structured array (1 or N rows)."""
    recs = [c.pack() for c in items]
    dt = recs[0].dtype
    for c, r in zip(items, recs):
        if r.dtype != dt:
            fail(field, type(c).__name__, f"has parameter layout {r.dtype} in one sample and {dt} in another",
                 "give samples of the same structure (same dimensions)")
    return recs[0].copy() if len(recs) == 1 else np.concatenate(recs)


def _check_sizes(plant, ctrl, ref, dist, act) -> None:
    """Every component's declared dimensions against the plant's, before any compiled code runs."""
    nx, nu, nd = plant.nx, plant.nu, plant.nd
    pn, cn = type(plant).__name__, type(ctrl).__name__
    if ctrl.nu != nu:
        fail("controller", cn, f"outputs {ctrl.nu} controls but the plant {pn} takes nu = {nu}",
             "build the controller for this plant's inputs")
    ny = ctrl.ny
    if ny is not None and ny != plant.ny:
        if plant.has_output:
            fail("controller", cn, f"reads a measurement of ny = {ny} values but the plant {pn} has "
                 f"ny = {plant.ny} outputs ({', '.join(plant.output_names)})",
                 f"give the law gains/matrices for {plant.ny} measured outputs")
        fail("controller", cn, f"reads a measurement of ny = {ny} values but the plant {pn} has nx = {nx} states",
             f"give the law gains/matrices for {nx} states (e.g. K of shape ({nu}, {nx}))")
    accepted = ctrl.accepts_reference
    if accepted is not None and ref.nr not in accepted:
        want = " or ".join(str(n) for n in accepted)
        fail("reference", type(ref).__name__, f"has nr = {ref.nr} channels but {cn} reads a reference of {want}",
             f"give a reference with {want} channels" if want != "0" else "leave the reference out")
    if dist.nd != nd:
        fail("disturbance", type(dist).__name__, f"has nd = {dist.nd} channels but the plant {pn} takes nd = {nd}",
             f"give a disturbance with {nd} channels")
    if act.n is not None and act.n != nu:
        fail("actuator", type(act).__name__, f"maps n = {act.n} commands but the plant {pn} takes nu = {nu}",
             f"give an actuator for {nu} inputs")


def simulate(plant, controller, x0, *, t_final: float, Ts: float, reference=None, disturbance=None,
             noise: GaussianNoise | None = None, sensor: Sensor | None = None, limits: Limits | None = None,
             actuator=None, substeps: int = 1, method: str = "rk4", record_every: int = 1,
             seed: int = 0, seeds=None, t0: float = 0.0, divergence_limit: float = 1e6,
             kernel: str | None = None, bounds: bool = True) -> SimResult:
    """Simulate the sampled-data closed loop for one sample or a batch.

    Parameters
    ----------
    plant : Plant or sequence of Plant
        True plant(s); a sequence gives one plant per sample (same class, any parameters).
    controller : Controller or sequence of Controller
        Law(s) built from the nominal model; one, or one per sample.
    x0 : array_like, shape (nx,) or (N, nx)
        Initial plant state(s).
    t_final, Ts : float
        Final time and controller sample period [s]; ``t_final`` must be a whole number of periods.
    reference : Reference, optional
        Desired trajectory (default: zero of the controller's reference size, or none).
    disturbance : Disturbance or sequence, optional
        Deterministic disturbance on the true plant, evaluated at every integration stage.
    noise : GaussianNoise, optional
        Seeded Gaussian disturbance added to ``d``, held ``noise.every`` periods.
    sensor : Sensor, optional
        Measurement noise and whole-sample delay.
    limits : Limits, optional
        Saturation and rate limit applied to the command.
    actuator : Actuator or sequence, optional
        Nonlinearity from limited command to plant input (true parameters; default identity).
    substeps : int
        Integration steps per control period (the control is constant within each).
    method : {"euler", "heun", "rk3", "rk4"}
        Explicit Runge-Kutta tableau.
    record_every : int
        Record one sample in ``record_every`` periods (decimation).
    seed : int
        Root seed; per-sample seeds are derived from it (``result.seeds``) unless ``seeds`` is given.
    seeds : array_like of int, optional
        Explicit per-sample noise seeds (e.g. to rerun sample i of a batch alone).
    t0 : float
        Start time [s].
    divergence_limit : float
        A sample whose state exceeds this in absolute value [state units] is marked DIVERGED.
    bounds : bool
        Also mark DIVERGED a sample whose recorded state leaves the plant's physical bounds
        (``Plant.bounds()``, e.g. a crane's rope above the trolley),
        checked on the records after the run (its records from there NaN; ``u_peak`` covers the whole
        run); ``False``: the divergence limit alone.
    kernel : {"auto", "scalar", "blocked"}, optional
        Which compiled loop runs (default ``"auto"``; ``$ROBUSTCTL_KERNEL`` changes the default for
        the process). The batch size never chooses: sample i gives the same bits alone and in any
        batch, on any thread count, under any of the three. ``"scalar"``: one sample at a time, the
        reference path (bit-identical to earlier releases), built as C by the system's compiler
        (:mod:`robustctl.engine.cloop`; a new plant/law pair in well under a second) or, where no
        compiler is found or a component uses a construct the C translator refuses, compiled by
        numba: the same bits (``result.info["build"]`` says which: ``"c"`` or ``"numba"``).
        ``"blocked"``: 32 samples at a time in vectorised code generated from the components'
        functions (see ``docs/performance.md``), for large Monte Carlo batches, built as C
        (:mod:`robustctl.engine.cblocked`) or, where no compiler is found or the translator refuses a
        construct, by numba: the same bits (``result.info["build"]``); it agrees with the scalar path
        to the last bits only (cos, sin, log are computed in arithmetic, real multiply-adds fused
        explicitly), and a combination the generator cannot rewrite runs scalar, with one
        :class:`~robustctl.engine.kernels.BlockedFallback` warning. ``"auto"``: the default of the
        caller, :func:`default_kernel` (``"scalar"`` unless a batch tool asked for ``"blocked"``:
        :func:`robustctl.analysis.montecarlo.run_chunked` and a sweep or tuning file's ``kernel``).
        The kernel that ran is ``result.info["kernel"]``: to rerun sample i of a batch alone with the
        same bits, pass its seed and that kernel. Either kernel runs a batch of at least
        ``PARALLEL_MIN_WORK`` (2 x 10^6) sample-substeps on ``NUMBA_NUM_THREADS`` threads (default one
        per CPU), a smaller one in the calling thread. A blocked block with a sin or cos argument
        beyond 2**20 rad reruns with the C library's functions there (the same bits elsewhere);
        ``result.info["reruns"]`` counts such blocks ({"safe": 1}).

    Returns
    -------
    SimResult
        Trajectories (sample, time, channel) with a per-sample status.

    Examples
    --------
    >>> import robustctl as rc
    >>> from robustctl.plants.linear import LinearPlant
    >>> from robustctl.controllers.state_feedback import StateFeedback
    >>> p = LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]])
    >>> res = rc.simulate(p, StateFeedback(K=[[1.0, 2.0]]), [1.0, 0.0], t_final=10.0, Ts=0.01)
    >>> bool(abs(res.x[0, -1, 0]) < 1e-2)
    True
    """
    plants = _as_list("plant", plant, Plant)
    ctrls = _as_list("controller", controller, Controller)
    p0, c0 = plants[0], ctrls[0]
    ref = reference if reference is not None else Zero(0)
    if not isinstance(ref, Reference):
        fail("reference", type(ref).__name__, "is not a Reference", "pass a robustctl Reference")
    dists = _as_list("disturbance", disturbance if disturbance is not None else NoDisturbance(p0.nd), Disturbance)
    acts = _as_list("actuator", actuator if actuator is not None else Identity(), Actuator)
    nx, nu, nd = p0.nx, p0.nu, p0.nd
    _check_sizes(p0, c0, ref, dists[0], acts[0])
    X0 = as_matrix("x0", x0)
    if X0.shape[1] != nx:
        fail("x0", x0, f"has {X0.shape[1]} states per sample, the plant has {nx}", f"give {nx} initial states")
    N = max(len(plants), len(ctrls), len(dists), len(acts), X0.shape[0])
    seed_arr = None if seeds is None else check_seeds("seeds", seeds, None if N == 1 else N)
    if seed_arr is not None and N == 1:
        N = seed_arr.size                        # one of everything and N seeds: N samples
    for name, n in (("plant", len(plants)), ("controller", len(ctrls)), ("disturbance", len(dists)),
                    ("actuator", len(acts)), ("x0", X0.shape[0])):
        if n not in (1, N):
            fail(name, f"{n} entries", f"does not match the batch size {N}", f"give 1 or {N} entries")
    X0 = np.array(np.broadcast_to(X0, (N, nx)), dtype=float, order="C")   # always a fresh writable array

    Ts = positive("Ts", Ts)
    t_final = positive("t_final", t_final)
    t0 = finite("t0", t0)
    periods = t_final / Ts
    if not periods <= 1e9:
        fail("t_final", t_final, f"is {periods:.3g} periods of Ts = {Ts:g} s, more than 1e9",
             "use a shorter horizon or a longer controller period")
    nsteps = int(round(periods))
    if abs(nsteps * Ts - t_final) > 1e-9 * max(1.0, t_final):
        fail("t_final", t_final, f"is not a whole number of periods Ts = {Ts}", "choose t_final = n * Ts")
    substeps = positive_int("substeps", substeps)
    if hasattr(p0, "check_step"):               # a plant with a step rule (plants.lagged: tau >= Ts / (2 substeps))
        for p in {id(q): q for q in plants}.values():
            p.check_step(Ts, substeps)
    record_every = positive_int("record_every", record_every)
    tab = get_method(method)
    TA, TB, TC = tab.arrays()
    divergence_limit = positive("divergence_limit", divergence_limit)

    noise = noise if noise is not None else GaussianNoise(0.0)
    if not isinstance(noise, GaussianNoise):
        fail("noise", type(noise).__name__, "is not a GaussianNoise", "pass robustctl.GaussianNoise(std, every)")
    sensor = sensor if sensor is not None else Sensor()
    limits = limits if limits is not None else Limits()
    umin, umax, rate = limits.arrays(nu)

    if seed_arr is None:
        root = check_seed("seed", seed)
        seed_arr = derive_seeds(root, N)
    else:
        root = None
        seed_arr = np.array(np.broadcast_to(seed_arr, (N,)), dtype=np.uint64, order="C")

    nt = nsteps // record_every + 1
    nr, nz = ref.nr, c0.nz
    ny = p0.ny
    nyrec = ny if p0.has_output else 0              # a full-state plant's y is x: not recorded twice
    nbytes = N * nt * (nx + 2 * nu + nr + nz + nyrec) * 8
    if nbytes > MAX_RECORD_BYTES:
        fail("record_every", record_every, f"would record {nbytes / 2**30:.1f} GiB of trajectories",
             f"raise record_every (e.g. {int(np.ceil(nbytes / MAX_RECORD_BYTES * record_every))}) or use fewer samples")
    fits_in_memory("record_every", record_every, nbytes,
                   "raise record_every (record fewer periods) or simulate fewer samples per call")
    out = {k: np.full((N, nt, n), np.nan) for k, n in (("x", nx), ("u", nu), ("v", nu), ("r", nr), ("z", nz),
                                                       ("y", nyrec))}
    status = np.zeros(N, dtype=np.int8)
    t_fail = np.full(N, np.nan)
    u_peak = np.zeros((N, nu))

    classes = (type(p0), type(c0), type(ref), type(dists[0]), type(acts[0]))
    cfg = Config(t0=float(t0), Ts=float(Ts), nsteps=nsteps, nsub=substeps, rec_every=record_every,
                 delay=int(sensor.delay), noise_std=noise.vector(nd), noise_every=int(noise.every),
                 meas_std=sensor.std_vector(ny), umin=umin, umax=umax, rate=rate, div_lim=float(divergence_limit),
                 TA=TA, TB=TB, TC=TC, nu=nu, nz=nz, nr=nr, nd=nd)
    outs = Outputs(x=out["x"], u=out["u"], v=out["v"], r=out["r"], z=out["z"], status=status, t_fail=t_fail,
                   u_peak=u_peak, y=out["y"])
    recs = (_stack("plant", plants), _stack("controller", ctrls), _stack("reference", [ref]),
            _stack("disturbance", dists), _stack("actuator", acts))
    sizes = {"nx": nx, "nu": nu, "nz": nz, "nr": nr, "nd": nd}
    # the indices each function's code reads and writes, against these sizes (before anything compiles)
    check_run(p0, c0, ref, dists[0], acts[0], recs, {**sizes, "ny": ny}, reference is not None)
    grab = _OPEN_LOOP.get()
    if grab is not None:                 # :func:`.stepping.open_loop`: this run's records and settings, nothing run
        grab.update(classes=classes, recs=recs, X0=X0, seeds=seed_arr, cfg=cfg, plant=p0, controllers=ctrls,
                    components=(p0, c0, ref, dists[0], acts[0]), sizes={**sizes, "ny": ny, "nyrec": nyrec})
        return None
    kind = _kernel_kind(kernel)
    sil = _cloop.generated_law(c0)
    if sil is not None:                  # robustctl.codegen.sil: the generated C runs as the law, on the scalar loop
        if kind == "blocked":
            fail("kernel", "blocked", "cannot run a generated law (its C runs on the scalar kernel's C build)",
                 "leave kernel out or give kernel=\"scalar\"")
        if len({r.tobytes() for r in recs[1]}) > 1:
            fail("controller", f"{len(ctrls)} laws", "differ, but a generated law has its parameters compiled in",
                 "give one law (or one sil(law) per simulate call)")
        kind = "scalar"
    components, scalar_sizes = (p0, c0, ref, dists[0], acts[0]), {**sizes, "ny": ny, "nyrec": nyrec}
    if DRY_RUN.get():                    # every input checked above; no kernel built or run, records zero
        ran, reruns, build_ran = "dry", None, "dry"
        for name in ("x", "u", "v", "r", "z", "y"):
            if isinstance(out.get(name), np.ndarray):
                out[name].fill(0.0)
    else:
        got = _run_blocked(classes, recs, sizes, X0, seed_arr, cfg, outs, warn=kind == "blocked",
                           scalar=(components, scalar_sizes)) if kind != "scalar" else None
        ran = "scalar" if got is None else "blocked"
        reruns, build_ran = got if got is not None else (None, ran)
    folder = None
    if ran == "scalar":
        build_ran, folder = _run_scalar(classes, components, recs, scalar_sizes, X0, seed_arr, cfg, outs,
                                        N * nsteps * substeps)
    t = t0 + np.arange(nt) * record_every * Ts
    if bounds:
        _leave_bounds(p0.bounds(), out, status, t_fail, t)
    return SimResult(t=t, x=out["x"], u=out["u"], v=out["v"], r=out["r"], z=out["z"], status=status,
                     t_fail=t_fail, u_peak=u_peak, seeds=seed_arr, root_seed=root, Ts=Ts, substeps=substeps,
                     method=tab.name, state_names=tuple(p0.state_names), input_names=tuple(p0.input_names),
                     controller_state_names=tuple(c0.state_names),
                     info={"nsteps": nsteps, "record_every": record_every, "noise_std": noise.vector(nd).tolist(),
                           "noise_every": noise.every, "sensor_noise_std": sensor.std_vector(ny).tolist(),
                           "delay": sensor.delay, "kernel": ran, "build": build_ran, "reruns": reruns or {},
                           **({"sil": str(folder) if folder else None} if sil is not None else {})},
                     y=out["y"] if p0.has_output else None,
                     output_names=tuple(p0.output_names) if p0.has_output else (), units=dict(p0.units))


def _leave_bounds(lohi, out, status, t_fail, t) -> None:
    """Mark DIVERGED each ok sample at its first record outside the plant's bounds (``t_fail`` that record's
    time, that record and the later ones NaN, as the kernel leaves a sample it stops)."""
    lo, hi = lohi
    if np.isinf(lo).all() and np.isinf(hi).all():
        return
    x = out["x"]
    outside = ((x < lo) | (x > hi)).any(axis=2)            # NaN compares False: records after a failure
    for i in np.flatnonzero((status == Status.OK) & outside.any(axis=1)):
        k = int(np.argmax(outside[i]))
        status[i], t_fail[i] = Status.DIVERGED, t[k]
        for arr in out.values():
            arr[i, k:] = np.nan


#: set within :func:`dry_run`: :func:`simulate` checks every input and returns zero-filled records without
#: building or running a kernel (what a sweep's check of the parameters a target reads runs on)
DRY_RUN = contextvars.ContextVar("robustctl_dry_run", default=False)


@contextlib.contextmanager
def dry_run():
    """Within (this thread or task): :func:`simulate` checks every input and returns zero-filled records of
    the right shapes, ``info["kernel"] == "dry"``; nothing is compiled or integrated."""
    token = DRY_RUN.set(True)
    try:
        yield
    finally:
        DRY_RUN.reset(token)


#: set by :func:`robustctl.engine.stepping.open_loop` to a dict: :func:`simulate` checks every input, puts the
#: records and the :class:`~.loop.Config` it would run into it and returns None (nothing allocated past that)
_OPEN_LOOP = contextvars.ContextVar("robustctl_open_loop", default=None)

KERNELS = ("auto", "scalar", "blocked")
#: what ``kernel="auto"`` means here: "scalar", or "auto-blocked" inside :func:`default_kernel` ("blocked")
_AUTO = contextvars.ContextVar("robustctl_auto_kernel", default="scalar")


@contextlib.contextmanager
def default_kernel(kernel: str):
    """Within the block, ``kernel="auto"`` means ``kernel`` ("scalar" or "blocked"; "blocked" falls back to
    the scalar kernel quietly for a combination the generator cannot rewrite). The batch tools use it
    (:func:`robustctl.analysis.montecarlo.run_chunked`, a sweep's ``kernel``): a setting of the study,
    recorded with it, never a function of how many samples one call holds.

    Examples
    --------
    >>> from robustctl.engine.simulate import default_kernel
    >>> with default_kernel("blocked"):
    ...     pass
    """
    kernel = choice("kernel", kernel, ("scalar", "blocked"))
    token = _AUTO.set("scalar" if kernel == "scalar" else "auto-blocked")
    try:
        yield
    finally:
        _AUTO.reset(token)


#: a batch of at least this many sample-substeps runs on threads (ranges of samples or blocks), a
#: smaller one in the calling thread (about a second of work: starting threads would not pay)
PARALLEL_MIN_WORK = 2 * 10**6


def _kernel_kind(kernel) -> str:
    """The kernel a run uses: "scalar", "blocked", or "auto-blocked" (blocked where the combination can be,
    quietly scalar where not): the argument, else ``$ROBUSTCTL_KERNEL``, "auto" meaning :func:`default_kernel`."""
    if kernel is None:
        kernel = os.environ.get("ROBUSTCTL_KERNEL") or "auto"
        if kernel not in KERNELS:
            fail("ROBUSTCTL_KERNEL", kernel, f"is not one of {', '.join(KERNELS)}",
                 "unset it or give auto, scalar or blocked")
    kernel = choice("kernel", kernel, KERNELS)
    return _AUTO.get() if kernel == "auto" else kernel


def _threads() -> int:
    """Threads a batch may use: numba's setting (``NUMBA_NUM_THREADS``, default one per CPU)."""
    import numba
    return max(1, int(numba.config.NUMBA_NUM_THREADS))


def _on_threads(call, n: int, per_task: int) -> None:
    """``call(a, b)`` for consecutive ranges of ``per_task`` of ``0 .. n - 1``, on up to :func:`_threads`
    threads (the compiled entries release the GIL); an error in one range is raised here."""
    bounds = [(a, min(n, a + per_task)) for a in range(0, n, per_task)]
    threads = min(_threads(), len(bounds))
    if threads <= 1:
        for a, b in bounds:
            call(a, b)
        return
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(threads, thread_name_prefix="robustctl") as pool:
        for _ in pool.map(lambda ab: call(*ab), bounds):
            pass


def _reference_table(ref_cls, R, cfg) -> np.ndarray:
    """The reference on the period grid (nsteps + 1, nr): its own kernel (:func:`.calls.tabulate`),
    compiled once per reference class and shared by every plant and law it runs with."""
    try:
        return component_calls(ref_cls).prepare("tabulate", R, cfg)(R, cfg)
    except ZeroDivisionError:
        raise _cloop.reference_zero_division(ref_cls.__name__) from None


def _run_scalar(classes, components, recs, sizes, X0, seed_arr, cfg, outs, work: int) -> str:
    """The scalar kernel over the batch: one range below ``PARALLEL_MIN_WORK`` sample-substeps, else
    ranges of about a quarter of a thread's share (samples that stop early leave room for others). The C
    build of the loop (:mod:`.cloop`) where it can be made, else the numba kernel: the same bits. Returns
    (the build that ran, "c" or "numba"; the C build's cache folder or None)."""
    N = X0.shape[0]
    per_task = N if work < PARALLEL_MIN_WORK else max(1, -(-N // (4 * _threads())))
    generated = _cloop.generated_law(components[1]) is not None      # robustctl.codegen.sil: C or nothing
    if generated:
        try:
            cl = _cloop.build(components, recs, sizes, _slots(classes)[0], cfg.TB.shape[0], cfg.Ts)
        except _cloop.CUnavailable as e:
            fix = ("write the law in the Python the C generator translates (docs/hardware.md), or simulate the "
                   "Python law itself" if getattr(e, "translation", False) else
                   "install a C compiler (gcc, or pip install ziglang) or set ROBUSTCTL_CC")
            raise KernelBuildError(f"the generated C of {type(components[1]).__name__} cannot run here: {e}. "
                                   f"Fix: {fix}") from None
    else:
        cl = _scalar_c_build(classes, components, recs, sizes, cfg)
    if cl is not None:
        _cloop.run(cl, recs, X0, seed_arr, cfg, outs, _on_threads, per_task, classes[2].__name__)
        return "c", cl.folder
    kernel = _closed_loop_kernel(*classes)
    rtab = _reference_table(classes[2], recs[2], cfg)
    P, C, _, Q, AP = recs
    args = (P, C, Q, AP, X0, seed_arr, cfg, rtab, outs, 0, N)
    entry = kernel.prepare("run_range", *args)
    _on_threads(lambda a, b: entry(P, C, Q, AP, X0, seed_arr, cfg, rtab, outs, a, b), N, per_task)
    return "numba", None


def _scalar_c_build(classes, components, recs, sizes, cfg):
    """The scalar kernel's C build of this combination (:mod:`.cloop`), or None where the numba build runs
    (``ROBUSTCTL_SCALAR=numba``, bounds checks, no compiler, a construct the translator refuses: said where
    ``ROBUSTCTL_CLOOP_DEBUG`` is set, and warned where ``$ROBUSTCTL_CC`` names a compiler that fails)."""
    if _scalar_build() != "c":
        return None
    try:
        return _cloop.build(components, recs, sizes, _slots(classes)[0], cfg.TB.shape[0], cfg.Ts)
    except _cloop.CUnavailable as e:
        if os.environ.get("ROBUSTCTL_CLOOP_DEBUG"):
            print(f"[cloop] {', '.join(c.__name__ for c in classes)}: {e}", file=sys.stderr)
        _cloop.unavailable_warning(e)
        return None


def _scalar_build() -> str:
    """"c" (the C build of the scalar loop where it can be made) or "numba" (``ROBUSTCTL_SCALAR=numba``, or
    bounds checks asked for)."""
    numba = os.environ.get("ROBUSTCTL_SCALAR", "").strip().lower() == "numba" or boundscheck()
    return "numba" if numba else "c"


_WARNED: set = set()
_BLOCKED: dict = {}


def _run_blocked(classes, recs, sizes, X0, seed_arr, cfg, outs, warn: bool = True, scalar=None) -> tuple | None:
    """Run the fast blocked kernel; a block that raised the range flags runs again with the safe one
    (in range, the two give the same bits: the batch is the safe kernel's, whichever samples share a
    block). Returns (the number of blocks rerun ({"safe": 1}, or {}), the build that ran: "c", "numba", or
    "c+numba" where the fast variant ran as C and the safe one's C build could not be made), or None
    (nothing run) when the combination has no blocked kernel (said once when ``warn``).
    The C build (:mod:`.cblocked`: the generated module translated, compiled by the system's compiler)
    runs where it can be made, the numba build elsewhere; both give the same bits. ``scalar``: (the
    components, the scalar loop's sizes), for the reference table of the C build (below)."""
    tableau = Tableau.of(cfg.TA, cfg.TB, cfg.TC)
    blocked = _blocked_kernel(classes, recs, sizes, tableau, warn)
    if blocked is None:
        return None
    make_fast, make_safe, layouts, texts = blocked
    tables = []
    for root, r in zip("pcqa", (recs[0], recs[1], recs[3], recs[4])):
        tables += layouts[root].tables(r)
    ptab = _blocked.Tables(*tables)
    N = X0.shape[0]
    nblocks = (N + _blocked.BLOCK - 1) // _blocked.BLOCK
    flagged = np.zeros(nblocks, dtype=np.bool_)
    per_task = nblocks if N * cfg.nsteps * cfg.nsub < PARALLEL_MIN_WORK else 1
    label = " + ".join(c.__name__ for c in classes)
    cb = _c_blocked(texts("fast"), sizes, label)
    try:
        rtab = _c_reference_table(classes, recs, cfg, scalar) if cb is not None else None
        if rtab is None:
            rtab = _reference_table(classes[2], recs[2], cfg)
        if cb is None:
            fast = make_fast()
            entry = fast.prepare("run_blocks", ptab, X0, seed_arr, cfg, rtab, outs, True, flagged, 0, nblocks)
    except KernelBuildError as e:              # generated code numba does not compile: the scalar path, said once
        _fallback(classes, recs, sizes, f"numba cannot compile the generated code: {e}", 4, warn, tableau)
        return None
    with _blocked_raises(label):
        if cb is not None:
            _cblocked.run(cb, ptab, X0, seed_arr, cfg, rtab, outs, True, flagged, _on_threads, nblocks, per_task)
        else:
            _on_threads(lambda a, b: entry(ptab, X0, seed_arr, cfg, rtab, outs, True, flagged, a, b), nblocks,
                        per_task)
    bad = np.flatnonzero(flagged)
    if not bad.size:
        return {}, "numba" if cb is None else "c"
    B = _blocked.BLOCK                          # those blocks again with the safe kernel (the others gave its bits)
    for b in bad:
        i0, i1 = b * B, min(N, (b + 1) * B)
        for name in ("x", "u", "v", "r", "z", "t_fail"):
            getattr(outs, name)[i0:i1] = np.nan
        outs.status[i0:i1] = 0
        outs.u_peak[i0:i1] = 0.0
    cs = _c_blocked(texts("safe"), sizes, label) if cb is not None else None
    if cs is not None:
        with _blocked_raises(label):
            _cblocked.run(cs, ptab, X0, seed_arr, cfg, rtab, outs, False, flagged, _on_threads, nblocks,
                          bad.size if per_task == nblocks else 1, blocks=bad)
        return {"safe": int(bad.size)}, "c"
    safe = make_safe().prepare("run_blocks", ptab, X0, seed_arr, cfg, rtab, outs, False, flagged, 0, 1)

    def rerun(a, b):
        for j in range(a, b):
            safe(ptab, X0, seed_arr, cfg, rtab, outs, False, flagged, int(bad[j]), int(bad[j]) + 1)
    with _blocked_raises(label):
        _on_threads(rerun, bad.size, bad.size if per_task == nblocks else 1)
    return {"safe": int(bad.size)}, "numba" if cb is None else "c+numba"


def _c_reference_table(classes, recs, cfg, scalar):
    """The reference table from the scalar kernel's C build of this combination (the numba kernel's bits), so
    that a blocked run on its C build uses no numba at all (its first call in a process costs about 0.7 CPU
    s); None where that build cannot be made or the scalar kernel is asked to run numba."""
    if scalar is None or _scalar_build() != "c" or _cloop.generated_law(scalar[0][1]) is not None:
        return None
    try:
        cl = _cloop.build(scalar[0], recs, scalar[1], _slots(classes)[0], cfg.TB.shape[0], cfg.Ts)
    except _cloop.CUnavailable:
        return None
    return _cloop.tabulate(cl, recs[2], cfg, classes[2].__name__)


@contextlib.contextmanager
def _blocked_raises(label: str):
    """A ZeroDivisionError out of the blocked kernel (a component's negative integer power of zero: numba raises
    it under the numpy error model too, and a lane cannot be told from its block) as an error that says so."""
    try:
        yield
    except ZeroDivisionError:
        raise ZeroDivisionError(f"{label}: a component raised a division by zero on the blocked kernel (a negative "
                                f"integer power of zero, x ** -n with x == 0), which cannot tell the sample that did. "
                                f"Fix: run it with kernel=\"scalar\", which stops that sample with status raised and "
                                f"runs the others") from None


def _c_blocked(generated, sizes, label):
    """The C build of a generated blocked module, or None where it cannot be made here (no compiler, a
    construct the translator does not handle: the numba build runs; ``ROBUSTCTL_BLOCKED=numba`` asks for
    numba, and so do bounds checks)."""
    if os.environ.get("ROBUSTCTL_BLOCKED", "").strip().lower() == "numba" or boundscheck():
        return None
    text, glob = generated
    try:
        return _cblocked.build(text, glob, sizes, label)
    except _cloop.CUnavailable as e:
        if os.environ.get("ROBUSTCTL_CLOOP_DEBUG"):
            print(f"robustctl: blocked C build of {label} unavailable: {e}", file=sys.stderr)
        _cloop.unavailable_warning(e, "blocked")
        return None


def _memo(classes, recs, sizes, tableau=None) -> tuple:
    """What a blocked kernel depends on: the component classes, their record layouts, the sizes (and the
    tableau, written into its loop)."""
    return classes + tuple(r.dtype for r in recs) + tuple(sorted(sizes.items())) + (tableau,)


def _fallback(classes, recs, sizes, why: str, stacklevel: int, warn: bool, tableau=None) -> None:
    """Remember that this combination runs scalar, and why; say so once (not when ``kernel="auto"`` chose
    the blocked kernel: that falls back quietly, and an explicit ``kernel="blocked"`` still says it)."""
    import warnings
    memo = _memo(classes, recs, sizes, tableau)
    _BLOCKED[memo] = why
    if warn and memo not in _WARNED:
        _WARNED.add(memo)
        warnings.warn(f"{', '.join(c.__name__ for c in classes)}: the blocked kernel cannot be used ({why}); "
                      f"running the scalar kernel", BlockedFallback, stacklevel=stacklevel)


def _blocked_kernel(classes, recs, sizes, tableau, warn: bool = True):
    """(fast kernel, builder of the safe kernel, layouts) of the blocked template for these classes and
    record layouts, or None (with one warning per combination) when the lane transform cannot rewrite
    them or the processor is not x86-64."""
    import platform
    memo = _memo(classes, recs, sizes, tableau)
    if memo in _BLOCKED:
        got = _BLOCKED[memo]
        if isinstance(got, str):                # known not to block: the reason
            _fallback(classes, recs, sizes, got, 5, warn, tableau)
            return None
        return got
    slots, desc = _slots(classes)
    try:
        if platform.machine().lower() not in ("x86_64", "amd64"):
            raise Unsupported(f"the processor is {platform.machine()} (the blocked kernel reads the x86 "
                              f"floating-point flags)")
        if classes[0].slot_function("output") is not full_state:
            raise Unsupported("the plant declares outputs y = h(t, x, u) (the blocked template measures the "
                              "full state)")
        layouts = {root: Layout(r.dtype) for root, r in zip("pcqa", (recs[0], recs[1], recs[3], recs[4]))}
        # a function of the time loop that makes arrays (an allocation per lane and period) runs on the scalar
        # kernel, as fast there as in lanes (the cart-pole's laws: 4.1-4.2 M sample-steps per CPU s on its C
        # build, 3.9-4.4 in a lane loop, docs/performance.md); the controller's init runs once per sample and may
        made = allocating(slots, layouts, sizes, _blocked.BLOCK) - {"ctrl_init"}
        if made:
            raise Unsupported(f"{', '.join(sorted(made))} makes arrays (np.empty, np.zeros...) inside the time "
                              f"loop")

        def generated(variant):
            small = ("plant_deriv", "ctrl_step") if variant == "fast" else ()
            text, glob, recips, small = generate(slots, layouts, sizes, _blocked.BLOCK, variant, small=small)
            loop = blockgen.source(sizes, tableau, {r: max(lay.nF, 1) for r, lay in layouts.items()},
                                   {r: max(lay.nI, 1) for r, lay in layouts.items()}, recips, small)
            code = text + "\n" + loop
            try:
                code = _cblocked.fuse(code, glob)       # explicit multiply-adds: the same bits in both builds
            except _cblocked.Untranslatable:
                pass
            return _field_map(classes, layouts, recips) + "\n\n" + code, glob     # the map: the first paragraph
        texts = functools.cache(generated)         # each variant's module, generated when first asked for
        texts("fast")                               # what cannot be generated is known now (safe: on a rerun)
        made: dict = {}

        def kernel(variant):                       # the numba build, made where the C build cannot be
            def make():
                if variant not in made:
                    made[variant] = build(_blocked, slots, desc, generated=texts(variant))
                return made[variant]
            return make
        got = (kernel("fast"), kernel("safe"), layouts, texts)
    except Unsupported as e:
        _fallback(classes, recs, sizes, f"it cannot be generated: {e}", 5, warn, tableau)
        return None
    _BLOCKED[memo] = got
    return got


def _field_map(classes, layouts, recips) -> str:
    """The generated blocked module's header: which parameter each row of its tables holds (the code reads
    row r of ``_rc_F_<root>`` for lane j at ``[r * 32 + j]``: ``_rc_F_p[160 + _rc_j]`` is row 5), and of
    which parameter each row of ``_rc_R_<root>`` is the reciprocal."""
    names = dict(zip("pcqa", (classes[0], classes[1], classes[3], classes[4])))
    lines = [f"# parameter tables: lane j reads row r of _rc_F_<root>, _rc_I_<root>, _rc_R_<root> at [r * "
             f"{_blocked.BLOCK} + j]"]
    for r, lay in layouts.items():
        lines += [f"# {r}: {names[r].__name__}"] + lay.field_map(r)
        for k, off in enumerate(recips.get(r, ())):
            field = next(".".join(path) + ("" if not leaf.shape else f"[{off - leaf.offset}]")
                         for path, leaf in lay.leaves.items() if leaf.table == "F"
                         and leaf.offset <= off < leaf.offset + (int(np.prod(leaf.shape)) if leaf.shape else 1))
            lines.append(f"#   _rc_R_{r} row {k}: 1 / {field}")
    return "\n".join(lines)


def _slots(classes) -> tuple[dict, dict]:
    """The slot functions of these component classes, and their descriptions, merged."""
    slots, desc = {}, {}
    for cls in classes:
        s, d = component_slots(cls)
        slots.update(s)
        desc.update(d)
    return slots, desc


def _closed_loop_kernel(*classes):
    """The :mod:`.loop` kernel for these component classes (plant, controller, reference, disturbance, actuator)."""
    return build(loop, *_slots(classes))
