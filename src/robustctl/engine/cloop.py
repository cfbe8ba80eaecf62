"""The closed loop in C: the scalar kernel of :mod:`.loop`, generated with the hardware translator and built by gcc.

For one combination of component classes (plant, controller, reference, disturbance, actuator) and
their record layouts, :func:`build` translates every slot function, and every helper it calls, with
:class:`robustctl.codegen.c.Translator` (the translator ``robustctl codegen`` uses for hardware: one
definition of the Python a slot may use, in docs/components.md), and with them the closed loop of one
sample, :func:`.loop.sample`, with every phase and helper it calls (``measure``, ``command``,
``hold_noise``, ``integrate``, ``state_status``, and the noise generator :func:`.rng.normals`): the
numba kernel's own source. :data:`LOOP` is what is left in C: ``run_range``'s buffers and the call of
the translated ``sample`` for each sample of a range, its arguments from :data:`ARGS`. The file is
compiled with the system's C compiler and loaded with :mod:`ctypes`.

**The same bits as the numba kernel.** The loop is numba's source, translated; the translator keeps
Python's (numba's) meaning of every construct (``tests/test_codegen_corpus.py``); the file is
compiled without contraction to fused multiply-adds (``-ffp-contract=off``) and without fast-math,
and calls the C library's cos, sin, log, exp as numba does (powers as numba's code computes them:
integer exponents by squaring, LLVM's rewrites of a constant-operand pow; a component's division by zero
stops its sample with status RAISED at the phase where numba's error model raises, which
:func:`.loop.sample` catches: its ``try``/``except`` becomes a test of ``rc_zerodiv`` after each call that
may divide by zero; integers are 64-bit). A sample therefore gives the same
bits on either build (``tests/test_cloop.py`` checks every phase and the hard cases; docs/engine.md),
and the numba kernel remains the path where no C compiler is found, a component uses a construct the
translator refuses (:class:`~robustctl.codegen.c.CodegenError`) or numba compiles one of its functions
with ``fastmath`` or a non-default ``error_model``.

**Cached under a key from the source.** The cache folder ``<cache>/cloop-<key>/`` holds
``kernel.c`` and ``kernel.so``; the key hashes the generated C, the compiler's version and flags
and the machine, so a component defined in ``__main__`` or a notebook cell (whose source
:func:`inspect.getsource` can read) is cached across processes like a library one, and any edit to
a slot function or a helper gives another file, hence another key. Source read from stdin has no
text to translate: that combination runs on the numba kernel, in memory.

Compiler: ``$ROBUSTCTL_CC`` if set (read once per process; one that does not run or fails, or that carries
an option changing IEEE arithmetic such as ``-ffast-math``, warns, and the numba build runs), else ``cc``,
``gcc`` or ``clang`` on PATH, else the ``ziglang`` package's ``zig cc`` (``pip install "robustctl[cc]"``);
``ROBUSTCTL_CC=none`` turns the C build off. ``ROBUSTCTL_CLOOP_DEBUG=1`` prints why a combination runs on
numba.
"""
from __future__ import annotations

import contextlib
import ctypes
import fcntl
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from .._fs import tmp_prefix, write_marker
from ..output import atomic_text
from ..errors import RobustCtlError

#: flags of every build: IEEE arithmetic as numba's (no contraction, no fast-math), errno not set by math calls
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-math-errno", "-fPIC", "-shared")
#: bumped when :data:`LOOP` or the way it is assembled changes (part of the key, as the source is)
VERSION = 6


class CUnavailable(RobustCtlError):
    """This combination cannot be built as C here (no compiler, untranslatable source): the numba kernel runs."""


# ---------------------------------------------------------------------- the loop
#: What both C builds of the loop use (this module's and :mod:`.cblocked`'s): the run's settings as ctypes
#: passes them (:class:`_Cfg`) and the two tests of the settings.
SHARED = r"""
typedef struct {
    double t0, Ts, div_lim;
    long long nsteps, nsub, rec_every, delay, noise_every, nt;
    const double *noise_std, *meas_std, *umin, *umax, *rate, *TA, *TB, *TC;
} rc_cfg;

static int rc_any_positive(const double *a, int n) {
    int j;
    for (j = 0; j < n; j++) if (a[j] > 0.0) return 1;
    return 0;
}

static int rc_any_finite_rate(const double *a, int n) {
    int j;
    for (j = 0; j < n; j++) if (a[j] < INFINITY) return 1;
    return 0;
}
"""

#: :func:`robustctl.engine.loop.run_range` in C: a range of samples, each run by the translated
#: :func:`.loop.sample` (``rc_loop_sample``, its arguments ``RC_SAMPLE_ARGS`` from :data:`ARGS`). ``RC_*`` sizes,
#: the component entries ``rc_plant_deriv`` ... and ``rc_loop_sample`` are defined by :func:`source` above it.
LOOP = SHARED + r"""
/* loop.run_range: samples i0 .. i1 - 1, each run by loop.sample (translated: rc_loop_sample); records of N or 1
   samples (stride 0: shared); 1 where out of memory */
RC_EXPORT int rc_run_range(char *P, long long sP, char *C, long long sC, char *Q, long long sQ, char *AP, long long sA,
                            const double *X0, const uint64_t *seeds, const rc_cfg *cfg, const double *rtab,
                            double *out_x, double *out_u, double *out_v, double *out_r, double *out_z, double *out_y,
                            signed char *status, double *t_fail, double *u_peak, long long i0, long long i1) {
    const double Ts = cfg->Ts, h = cfg->Ts / (double)cfg->nsub;
    const int any_dnoise = rc_any_positive(cfg->noise_std, RC_ND), any_mnoise = rc_any_positive(cfg->meas_std, RC_NY);
    const int any_rate = rc_any_finite_rate(cfg->rate, RC_NU);
    const long long nt = cfg->nt, delay = cfg->delay;
    /* the per-sample vectors and the delay line in one heap block (a large state would overflow the stack) */
    const size_t nbuf = (size_t)RC_BUF(RC_NX), nk = (size_t)RC_BUF(RC_NS * RC_NX), nyb = (size_t)RC_BUF(RC_NY);
    const size_t nrb = (size_t)RC_BUF(RC_NR), nzb = (size_t)RC_BUF(RC_NZ), nub = (size_t)RC_BUF(RC_NU);
    const size_t ndb = (size_t)RC_BUF(RC_ND), nline = (size_t)(cfg->delay + 1) * nyb;
    const size_t nwork = 2 * nbuf + nk + 3 * nyb + nrb + 2 * nzb + 4 * nub + 3 * ndb + nline;
    double *work = (double *)calloc(nwork, sizeof(double));
    double *x, *xs, *K, *y, *yo, *mnoise, *r, *z, *znew, *u, *ulim, *uprev, *v, *dn, *dd, *d, *ybuf;
    long long i;
    if (work == NULL) return 1;
    rc_zerodiv = 0;
    x = work; xs = x + nbuf; K = xs + nbuf; y = K + nk; yo = y + nyb; mnoise = yo + nyb; r = mnoise + nyb;
    z = r + nrb; znew = z + nzb; u = znew + nzb; ulim = u + nub; uprev = ulim + nub; v = uprev + nub;
    dn = v + nub; dd = dn + ndb; d = dd + ndb; ybuf = d + ndb;
    (void)Ts; (void)h; (void)nt; (void)delay; (void)any_dnoise; (void)any_mnoise; (void)any_rate;
    for (i = i0; i < i1; i++) {
        RC_P_T *p = (RC_P_T *)(P + i * sP);
        RC_C_T *c = (RC_C_T *)(C + i * sC);
        RC_Q_T *q = (RC_Q_T *)(Q + i * sQ);
        RC_A_T *ap = (RC_A_T *)(AP + i * sA);
        uint64_t seed = seeds[i];
        double tf[2] = {0.0, 0.0};
        long long code;
        int j;
        memset(work, 0, nwork * sizeof(double));
        for (j = 0; j < RC_NX; j++) x[j] = X0[i * RC_NX + j];
        code = rc_loop_sample(RC_SAMPLE_ARGS);
        if (code != RC_OK) {
            status[i] = (signed char)code;
            t_fail[i] = tf[0];
        }
    }
    free(work);
    return 0;
}

/* loop.observe_range: the step API's measurement of samples i0 .. i1 - 1 at their periods, by loop.observe_one */
RC_EXPORT int rc_observe_range(char *P, long long sP, double *X, double *V, const uint64_t *seeds, const long long *steps,
                               const rc_cfg *cfg, double *YBUF, double *Y, signed char *status, double *t_fail,
                               long long i0, long long i1) {
    const int any_mnoise = rc_any_positive(cfg->meas_std, RC_NY);
    const long long delay = cfg->delay;
    const double Ts = cfg->Ts;
    double mnoise[RC_BUF(RC_NY)] = {0}, yo[RC_BUF(RC_NY)] = {0};
    long long i;
    rc_zerodiv = 0;
    for (i = i0; i < i1; i++) {
        RC_P_T *p = (RC_P_T *)(P + i * sP);
        double *x = X + i * RC_NX, *v = V + i * RC_NU, *y = Y + i * RC_NY, *ybuf = YBUF + i * (delay + 1) * RC_NY;
        const long long k = steps[i];
        const uint64_t seed = seeds[i];
        const long long code = rc_loop_observe_one(RC_OBSERVE_ARGS);
        if (code != RC_OK && status[i] == RC_OK) {
            status[i] = (signed char)code;
            t_fail[i] = cfg->t0 + (double)k * cfg->Ts;
        }
    }
    return 0;
}

/* loop.advance_range: the step API's period of samples i0 .. i1 - 1, by loop.advance_one */
RC_EXPORT int rc_advance_range(char *P, long long sP, char *Q, long long sQ, char *AP, long long sA, double *X, double *U,
                               double *V, double *ULIM, double *UPREV, double *DN, const uint64_t *seeds,
                               long long *steps, const rc_cfg *cfg, signed char *status, double *t_fail,
                               long long i0, long long i1) {
    const int any_dnoise = rc_any_positive(cfg->noise_std, RC_ND), any_rate = rc_any_finite_rate(cfg->rate, RC_NU);
    const double Ts = cfg->Ts, h = cfg->Ts / (double)cfg->nsub;
    double xs[RC_BUF(RC_NX)] = {0}, K[RC_BUF(RC_NS * RC_NX)] = {0}, xk[RC_BUF(RC_NX)] = {0};
    double dd[RC_BUF(RC_ND)] = {0}, d[RC_BUF(RC_ND)] = {0}, tf[2] = {0};
    long long i;
    rc_zerodiv = 0;
    for (i = i0; i < i1; i++) {
        RC_P_T *p = (RC_P_T *)(P + i * sP);
        RC_Q_T *q = (RC_Q_T *)(Q + i * sQ);
        RC_A_T *ap = (RC_A_T *)(AP + i * sA);
        double *x = X + i * RC_NX, *u = U + i * RC_NU, *v = V + i * RC_NU, *ulim = ULIM + i * RC_NU;
        double *uprev = UPREV + i * RC_NU, *dn = DN + i * RC_ND;
        const long long k = steps[i];
        const uint64_t seed = seeds[i];
        long long code;
        if (status[i] != RC_OK) continue;
        code = rc_loop_advance_one(RC_ADVANCE_ARGS);
        if (tf[1] > 0.0) steps[i] += 1;
        if (code != RC_OK) {
            status[i] = (signed char)code;
            t_fail[i] = tf[0];
        }
    }
    return 0;
}

/* calls.tabulate: the reference on the period grid (nsteps + 1, nr) */
RC_EXPORT int rc_tabulate(char *R, const rc_cfg *cfg, double *rtab) {
    long long k;
    rc_zerodiv = 0;
    for (k = 0; k <= cfg->nsteps; k++) rc_ref_eval(cfg->t0 + (double)k * cfg->Ts, (RC_R_T *)R, rtab + k * RC_NR);
    return rc_zerodiv ? 2 : 0;
}
"""


class _Cfg(ctypes.Structure):
    _fields_ = [("t0", ctypes.c_double), ("Ts", ctypes.c_double), ("div_lim", ctypes.c_double),
                ("nsteps", ctypes.c_longlong), ("nsub", ctypes.c_longlong), ("rec_every", ctypes.c_longlong),
                ("delay", ctypes.c_longlong), ("noise_every", ctypes.c_longlong), ("nt", ctypes.c_longlong)] + \
               [(n, ctypes.c_void_p) for n in ("noise_std", "meas_std", "umin", "umax", "rate", "TA", "TB", "TC")]


#: What :data:`LOOP`'s entries hand the loop.py functions they call (:func:`.loop.sample`, :func:`.loop.observe_one`,
#: :func:`.loop.advance_one`, translated with every phase and helper they call), by parameter name: its
#: translator kind (``r`` real, ``i`` integer, ``n`` / ``p`` an integer the loop guarantees >= 0 / > 0, validated
#: by simulate: the period, the delay, the substeps, the decimation and the noise hold; ``u`` uint64; ``v`` a
#: vector, passed with its length; ``m`` a 2-D array, passed with its element and column counts; ``P``, ``C``,
#: ``Q``, ``A`` a component's record), its C value in the entry and, for an array, its length and column count.
ARGS = {
    "t0": ("r", "cfg->t0"), "Ts": ("r", "Ts"), "h": ("r", "h"), "nsteps": ("n", "cfg->nsteps"),
    "nsub": ("p", "cfg->nsub"), "rec_every": ("p", "cfg->rec_every"), "delay": ("n", "delay"),
    "noise_every": ("p", "cfg->noise_every"), "div_lim": ("r", "cfg->div_lim"), "k": ("n", "k"),
    "TA": ("m", "cfg->TA", "RC_NS * RC_NS", "RC_NS"), "TB": ("v", "cfg->TB", "RC_NS"), "TC": ("v", "cfg->TC", "RC_NS"),
    "noise_std": ("v", "cfg->noise_std", "RC_ND"), "meas_std": ("v", "cfg->meas_std", "RC_NY"),
    "umin": ("v", "cfg->umin", "RC_NU"), "umax": ("v", "cfg->umax", "RC_NU"), "rate": ("v", "cfg->rate", "RC_NU"),
    "any_dnoise": ("i", "any_dnoise"), "any_mnoise": ("i", "any_mnoise"), "any_rate": ("i", "any_rate"),
    "rtab": ("m", "rtab", "(cfg->nsteps + 1) * RC_NR", "RC_NR"),
    "p": ("P", "p"), "c": ("C", "c"), "q": ("Q", "q"), "ap": ("A", "ap"), "seed": ("u", "seed"),
    "ybuf": ("m", "ybuf", "(delay + 1) * RC_NY", "RC_NY"), "K": ("m", "K", "RC_NS * RC_NX", "RC_NX"),
    **{n: ("v", n, "RC_NX") for n in ("x", "xs", "xk")}, **{n: ("v", n, "RC_NY") for n in ("y", "yo", "mnoise")},
    "r": ("v", "r", "RC_NR"), **{n: ("v", n, "RC_NZ") for n in ("z", "znew")},
    **{n: ("v", n, "RC_NU") for n in ("u", "ulim", "uprev", "v")}, **{n: ("v", n, "RC_ND") for n in ("dn", "dd", "d")},
    **{f"r{n}": ("m", f"out_{n} + i * nt * RC_{m}", f"nt * RC_{m}", f"RC_{m}")
       for n, m in (("x", "NX"), ("u", "NU"), ("v", "NU"), ("r", "NR"), ("z", "NZ"), ("y", "NYREC"))},
    "upeak": ("v", "u_peak + i * RC_NU", "RC_NU"), "tf": ("v", "tf", "2"),
}


def _call(fn, kinds: dict) -> tuple:
    """(the translator's parameter kinds of the loop.py function ``fn``, the C arguments :data:`ARGS` gives it)."""
    import inspect
    from ..codegen.c import ARRAY, ARRAY2, INT, NONNEG_INT, POS_INT, REAL, U64
    kind = {"r": REAL, "i": INT, "n": NONNEG_INT, "p": POS_INT, "u": U64, "v": ARRAY, "m": ARRAY2}
    sig, args = [], []
    for name in inspect.signature(fn).parameters:
        k, value, *dims = ARGS[name]
        sig.append(kinds[k] if k.isupper() else kind[k])
        args.append(f"(double *){value}" if dims else value)
        args += [f"(long long)({n})" for n in dims]
    return tuple(sig), ", ".join(args)


#: the C prefix of each component's record type (RC_P_T ...), in simulate's order of the components
_PREFIX = {"plant": "P", "controller": "C", "reference": "R", "disturbance": "Q", "actuator": "A"}


#: the controller entries of a generated law (software in the loop): the engine's vectors converted to the
#: law's precision and back; its state lives in the engine's z between periods (float -> double -> float
#: is exact, so a float32 law keeps its float state)
_SIL = """static void rc_ctrl_init(double t, double *y, double *r, RC_C_T *c, double *z) {{
    {R} yy[RC_BUF(RC_NY)], rr[RC_BUF(RC_NR)]; {base}_state s; int j;
    (void)c;
    for (j = 0; j < RC_NY; j++) yy[j] = ({R})y[j];
    for (j = 0; j < RC_NR; j++) rr[j] = ({R})r[j];
    {base}_init(&s, ({R})t, yy, rr);
    for (j = 0; j < RC_NZ; j++) z[j] = (double)s.z[j];
}}
static void rc_ctrl_step(double t, double Ts, double *y, double *r, RC_C_T *c, double *z, double *u, double *znew) {{
    {R} yy[RC_BUF(RC_NY)], rr[RC_BUF(RC_NR)], uu[RC_BUF(RC_NU)]; {base}_state s; int j;
    (void)c; (void)Ts;
    for (j = 0; j < RC_NZ; j++) s.z[j] = ({R})z[j];
    for (j = 0; j < RC_NY; j++) yy[j] = ({R})y[j];
    for (j = 0; j < RC_NR; j++) rr[j] = ({R})r[j];
    for (j = 0; j < RC_NU; j++) uu[j] = ({R})u[j];     /* an entry the law does not write keeps its value */
    {base}_step(&s, ({R})t, yy, rr, uu);
    for (j = 0; j < RC_NU; j++) u[j] = (double)uu[j];
    for (j = 0; j < RC_NZ; j++) znew[j] = (double)s.z[j];
}}"""


def generated_law(controller):
    """(precision, C name) of a law made by :func:`robustctl.codegen.sil`, else None."""
    return getattr(type(controller), "_rc_generated", None)


def source(components, recs, sizes: dict, slots: dict, ns: int, Ts: float = 0.0) -> tuple[str, dict]:
    """The C file of one combination and the files it includes: the translated slot functions
    (``components``: one instance of each of plant, controller, reference, disturbance, actuator;
    ``recs`` their packed records; ``slots`` the template slot -> function map of
    :func:`.kernels.component_slots`), then :data:`LOOP`. For a law of :func:`robustctl.codegen.sil`,
    its files as ``robustctl codegen`` writes them at period ``Ts`` ({name: text}), compiled on their own
    and linked with the loop."""
    from ..codegen.c import Translator, _Record
    from . import contract
    from .result import Status
    from . import loop
    tr = Translator("float64", zero_division=True, integer="long long", length="long long", enums={Status: "RC"},
                    try_modules=(loop.__name__,),
                    externs={slot: f"rc_{slot}" for slot in contract.TEMPLATE})
    structs, enums, entries, kinds = [], [], [], {}
    for kind, idx in contract.OWNER.items():
        prefix = _PREFIX[kind]
        rec = _Record(tr, f"rc{prefix.lower()}")
        kinds[prefix] = rec.build(components[idx], recs[idx].dtype, f"rc{prefix.lower()}_params")
        structs += [text for _, text, _ in rec.structs]
        enums += rec.enum_text
    law = generated_law(components[1])
    extra = {}
    if law is not None:                         # software in the loop: the law as robustctl codegen writes it
        from ..codegen.c import generate
        from ..codegen.sil import plain
        precision, name = law
        extra[f"{name}.h"], extra[f"{name}.c"] = generate(plain(components[1]), Ts=Ts, ny=sizes["ny"], nr=sizes["nr"],
                                                          precision=precision, name=name)
        entries.append(_SIL.format(base=name, P=name.upper(), R="double" if precision == "float64" else "float"))
    for slot in contract.TEMPLATE:
        if law is not None and slot in ("ctrl_init", "ctrl_step"):
            continue
        prefix = _PREFIX[contract.BY_TEMPLATE[slot].kind]
        f = tr.function(slots[slot], contract.translator_kinds(slot, kinds[prefix]))
        entries.append(f"static void rc_{slot}({contract.c_params(slot, f'RC_{prefix}_T')}) "
                       f"{{ {f.name}({contract.c_call(slot)}); }}")
    # the phases of a period, translated from loop.py (they call the entries above, declared here)
    protos = [f"static void rc_{slot}({contract.c_params(slot, f'RC_{_PREFIX[contract.BY_TEMPLATE[slot].kind]}_T')});"
              for slot in contract.TEMPLATE]
    calls = {}
    for fn, macro in ((loop.sample, "RC_SAMPLE_ARGS"), (loop.observe_one, "RC_OBSERVE_ARGS"),
                      (loop.advance_one, "RC_ADVANCE_ARGS")):
        sig, calls[macro] = _call(fn, kinds)
        tr.function(fn, sig, top=True)
    loop_text = LOOP
    for macro, args in calls.items():
        loop_text = loop_text.replace(macro, args)
    defs = [f"#define RC_{n.upper()} {int(v)}" for n, v in sizes.items()] + [f"#define RC_NS {int(ns)}"]
    defs += [f"#define RC_{prefix}_T {kinds[prefix].ctype}" for prefix in "PCRQA"]
    defs += [f"#define RC_{s.name} {int(s)}" for s in Status]
    defs += ["static __thread int rc_zerodiv;   /* a component divided by zero in this range (numba raises) */"]
    defs += ["#define RC_BUF(n) ((n) > 0 ? (n) : 1)", "#define RC_EXPORT __attribute__((visibility(\"default\")))"]
    head = ["/* Generated by robustctl from the component functions below: do not edit. */",
            "#include <math.h>", "#include <stdint.h>", "#include <stdlib.h>", "#include <string.h>"]
    head += [f'#include "{n}"' for n in extra if n.endswith(".h")]
    text = "\n".join(head + defs + enums + structs + protos + [tr.source()] + entries + [loop_text])
    return text, extra


# ---------------------------------------------------------------------- compiler and cache
_CC: list = []


def compiler() -> list | None:
    """The C compiler command (a list) or None: ``$ROBUSTCTL_CC`` (``none`` for none), cc, gcc, ``zig cc``."""
    if _CC:
        return _CC[0]
    env = os.environ.get("ROBUSTCTL_CC")
    cmd = None
    if env:
        cmd = None if env.strip().lower() == "none" else env.split()
    else:
        for name in ("cc", "gcc", "clang"):
            path = shutil.which(name)
            if path:
                cmd = [path]
                break
        if cmd is None:
            with contextlib.suppress(ImportError):
                import ziglang  # noqa: F401
                cmd = [sys.executable, "-m", "ziglang", "cc"]
    _CC.append(cmd)
    return cmd


@contextlib.contextmanager
def _locked(folder: Path):
    fh = open(folder / ".lock", "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX)
        yield
    finally:
        fh.close()


_VERSION_OF: dict = {}


def _compiler_version(cmd) -> str:
    key = tuple(cmd)
    if key not in _VERSION_OF:
        try:
            r = subprocess.run([*cmd, "--version"], capture_output=True, text=True, timeout=30)
            _VERSION_OF[key] = r.stdout.splitlines()[0] if r.stdout else r.stderr[:200]
        except (OSError, subprocess.SubprocessError) as e:
            raise CUnavailable(f"the C compiler {' '.join(cmd)} does not run ({e})") from None
    return _VERSION_OF[key]


class CLoop:
    """A loaded C build of one combination: ``run_range`` and ``tabulate`` (ctypes functions), its folder."""

    def __init__(self, lib, folder: Path | None, key: str):
        self.lib, self.folder, self.key = lib, folder, key
        vp, ll = ctypes.c_void_p, ctypes.c_longlong
        lib.rc_run_range.argtypes = [vp, ll, vp, ll, vp, ll, vp, ll, vp, vp, vp, vp, vp, vp, vp, vp, vp, vp, vp, vp,
                                     vp, ll, ll]
        lib.rc_run_range.restype = ctypes.c_int
        lib.rc_tabulate.argtypes = [vp, vp, vp]
        lib.rc_tabulate.restype = ctypes.c_int
        lib.rc_observe_range.argtypes = [vp, ll, vp, vp, vp, vp, vp, vp, vp, vp, vp, ll, ll]
        lib.rc_observe_range.restype = ctypes.c_int
        lib.rc_advance_range.argtypes = [vp, ll, vp, ll, vp, ll] + [vp] * 11 + [ll, ll]
        lib.rc_advance_range.restype = ctypes.c_int


#: seconds a compile may take before the numba build runs instead (a hung compiler never hangs a run)
COMPILE_TIMEOUT = 300


def _compile(cmd, src: Path, out: Path, extra=(), cflags=CFLAGS) -> None:
    """``src`` and the C files ``extra`` (beside it) into the shared library ``out``."""
    others = [str(src.parent / n) for n in extra if n.endswith(".c")]
    try:
        r = subprocess.run([*cmd, *cflags, f"-I{src.parent}", str(src), *others, "-o", str(out), "-lm"],
                           capture_output=True, text=True, timeout=COMPILE_TIMEOUT)
    except subprocess.TimeoutExpired:
        raise CUnavailable(f"the C compiler {' '.join(cmd)} did not finish in {COMPILE_TIMEOUT} s") from None
    except OSError as e:
        raise CUnavailable(f"the C compiler {' '.join(cmd)} does not run ({e})") from None
    if r.returncode:
        raise CUnavailable(f"the C compiler failed on the generated loop ({src}):\n{r.stderr[:2000]}")


_LOADED: dict = {}


def _sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _intact(folder: Path, text: str, extra: dict) -> bool:
    """The cached build in ``folder`` is this source's, whole: its ``kernel.c`` is ``text`` and its
    ``kernel.so`` has the checksum recorded when it was compiled (a truncated or foreign library is
    compiled again, never loaded)."""
    try:
        info = json.loads((folder / "info.json").read_text())
        return ((folder / "kernel.c").read_text() == text and _sha(folder / "kernel.so") == info["so_sha256"]
                and all((folder / n).read_text() == t for n, t in extra.items()))
    except (OSError, ValueError, KeyError, TypeError):
        return False


#: compiler options that change IEEE arithmetic: a ROBUSTCTL_CC holding one builds nothing (numba runs, with a warning)
UNSAFE_OPTIONS = frozenset({"-ffast-math", "-Ofast", "-ffinite-math-only", "-fno-trapping-math",
                            "-funsafe-math-optimizations", "-fassociative-math", "-freciprocal-math",
                            "-fno-signed-zeros", "-fno-honor-nans", "-fno-honor-infinities", "-menable-unsafe-fp-math"})

#: the files of a cache folder that ``load`` writes itself (an ``extra`` file may not take these names)
RESERVED = ("kernel.c", "kernel.so", "info.json", ".lock", ".robustctl")


def load(text: str, label: str = "", extra: dict | None = None, *, cflags=CFLAGS, template: str = "cloop",
         wrap=None):
    """Compile (or find in the cache) and load the C file ``text`` with the files ``extra`` ({name: text}:
    headers it includes, sources linked with it); ``label``: what it is, for ``cache info``. ``template``
    names the cache folder (``<template>-<key>``) and ``wrap(lib, folder, key)`` makes the loaded object
    (:class:`CLoop` by default; the blocked kernel's C build passes its own)."""
    wrap = wrap or CLoop
    extra = dict(extra or {})
    from .kernels import _cache_unusable, _writable, cache_root
    cmd = compiler()
    if cmd is None:
        raise CUnavailable("no C compiler (set ROBUSTCTL_CC, install gcc, or pip install ziglang)")
    unsafe = [o for o in cmd[1:] if o in UNSAFE_OPTIONS or o.startswith("-ffp-model=fast")]
    if unsafe:
        raise CUnavailable(f"the compiler option {' '.join(unsafe)} changes the IEEE arithmetic the engine relies on "
                           f"(its NaN and range checks, the numba build's bits; a fast-math library also sets "
                           f"flush-to-zero for the whole process): drop it from ROBUSTCTL_CC")
    taken = sorted(set(extra) & set(RESERVED))
    if taken:
        raise ValueError(f"extra files {taken} would overwrite the cache folder's own files {RESERVED}: rename them")
    h = hashlib.sha256()
    # the whole compiler command, not only its version line: ROBUSTCTL_CC="cc -ffast-math" or a ccache wrapper
    # print the same version as the plain compiler and must not share its kernels
    for part in (text, *[f"{n}\0{t}" for n, t in sorted(extra.items())], " ".join(cflags), " ".join(cmd),
                 _compiler_version(cmd), platform.machine(), str(VERSION)):
        h.update(part.encode() + b"\0")
    key = h.hexdigest()[:24]
    got = _LOADED.get(key)
    if got is not None:
        return got
    root = cache_root()
    if _writable(root):
        folder = root / f"{template}-{key}"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with _locked(folder):
                so, src, info = folder / "kernel.so", folder / "kernel.c", folder / "info.json"
                if not _intact(folder, text, extra):
                    # the marker first: a folder whose compile fails (or is killed) is still robustctl's, and
                    # `cache clear` removes it; temporaries carry the pid (kernels._TEMPORARY)
                    write_marker(folder, "kernel", ("kernel.c", "kernel.so", "info.json", ".lock", *extra),
                                 template=template)
                    for n, t in extra.items():
                        atomic_text(folder / n, t)
                    fd, tmp_c = tempfile.mkstemp(dir=folder, prefix=tmp_prefix("kernel.c"), suffix=".c")
                    with os.fdopen(fd, "w") as f:
                        f.write(text)
                    os.chmod(tmp_c, 0o644)
                    tmp_so = folder / f"{tmp_prefix('kernel.so')}so"
                    try:
                        _compile(cmd, Path(tmp_c), tmp_so, extra, cflags)
                        digest = _sha(tmp_so)
                        os.replace(tmp_so, so)
                        os.replace(tmp_c, src)
                    finally:
                        for t in (tmp_c, tmp_so):
                            with contextlib.suppress(FileNotFoundError):
                                os.unlink(t)
                    atomic_text(info, json.dumps({"template": template, "label": label, "so_sha256": digest,
                                                  "compiler": " ".join(cmd), "cflags": list(cflags)}, indent=1))
                lib = ctypes.CDLL(str(so))
        except OSError as e:
            _cache_unusable(root, e)
        else:
            _LOADED[key] = got = wrap(lib, folder, key)
            return got
    with tempfile.TemporaryDirectory(prefix=f"robustctl-{template}-") as tmp:      # in memory: a private copy
        src, so = Path(tmp) / "kernel.c", Path(tmp) / "kernel.so"
        src.write_text(text)
        for n, t in extra.items():
            (Path(tmp) / n).write_text(t)
        _compile(cmd, src, so, extra, cflags)
        lib = ctypes.CDLL(str(so))
    _LOADED[key] = got = wrap(lib, None, key)
    return got


_BUILT: dict = {}


def build(components, recs, sizes: dict, slots: dict, ns: int, Ts: float) -> CLoop:
    """The loaded C loop of this combination (translated, compiled or taken from the cache); raises
    :class:`CUnavailable` where it cannot be built (the caller runs the numba kernel)."""
    from ..codegen.c import CodegenError
    memo = (tuple(type(c) for c in components), tuple(r.dtype for r in recs), tuple(sorted(sizes.items())), ns)
    if generated_law(components[1]) is not None:          # parameters and Ts compiled in: part of what it is
        memo += (recs[1].tobytes(), float(Ts))
    def make():
        text, extra = source(components, recs, sizes, slots, ns, Ts)
        return load(text, " + ".join(type(c).__name__ for c in components), extra)
    return remembered(_BUILT, memo, make, CodegenError, "a component cannot be translated to C")


def remembered(memo: dict, key, make, refused, why: str):
    """``memo[key]``, made by ``make()`` the first time: a build, or the :class:`CUnavailable` it raised (or
    that a ``refused`` translation error becomes, marked ``translation``), raised again on every call."""
    got = memo.get(key)
    if got is None:
        try:
            got = make()
        except refused as e:
            got = CUnavailable(f"{why} ({e})")
            got.translation = True
        except CUnavailable as e:
            got = e
        memo[key] = got
    if isinstance(got, CUnavailable):
        raise got
    return got


def _ptr(a) -> int:
    return a.ctypes.data


def cfg_struct(cfg, nt: int):
    """The C ``rc_cfg`` of a :class:`.loop.Config` (and the arrays it points into, kept alive with it)."""
    arrays = [np.ascontiguousarray(getattr(cfg, n), dtype=float) for n in
              ("noise_std", "meas_std", "umin", "umax", "rate", "TA", "TB", "TC")]
    s = _Cfg(cfg.t0, cfg.Ts, cfg.div_lim, cfg.nsteps, cfg.nsub, cfg.rec_every, cfg.delay, cfg.noise_every, nt,
             *[_ptr(a) for a in arrays])
    return s, arrays


def reference_zero_division(name: str) -> ZeroDivisionError:
    """The error of a reference that divided by zero on the period grid (numba's and the C build's alike)."""
    return ZeroDivisionError(f"the reference {name} divided by zero on the period grid t0 + k Ts (one table serves "
                             f"every sample, so the run stops). Fix: keep its divisors away from zero at those times")


def tabulate(cl: CLoop, R, cfg, name: str, cref=None) -> np.ndarray:
    """The reference on the period grid, (nsteps + 1, nr), by the C build's ``rc_tabulate`` (the numba
    kernel's bits; the blocked kernel's C build takes its table from here too); ``name``: the reference's,
    for the error of a division by zero."""
    keep = None
    if cref is None:
        c, keep = cfg_struct(cfg, 1)
        cref = ctypes.byref(c)
    rtab = np.empty((cfg.nsteps + 1, cfg.nr))
    if cl.lib.rc_tabulate(_ptr(R), cref, _ptr(rtab)) == 2:
        raise reference_zero_division(name)
    del keep
    return rtab


def run(cl: CLoop, recs, X0, seeds, cfg, outs, on_threads, per_task, ref_name: str) -> None:
    """Run the batch on the C loop: the reference (class ``ref_name``) tabulated, then ranges of samples
    (``on_threads``)."""
    P, C, R, Q, AP = recs
    nt = outs.x.shape[1]
    c, keep = cfg_struct(cfg, nt)
    cref = ctypes.byref(c)
    rtab = tabulate(cl, R, cfg, ref_name, cref)
    stride = [0 if r.shape[0] == 1 else r.dtype.itemsize for r in (P, C, Q, AP)]
    N = X0.shape[0]
    assert outs.status.dtype == np.int8 and seeds.dtype == np.uint64

    def call(a, b):
        failed = cl.lib.rc_run_range(_ptr(P), stride[0], _ptr(C), stride[1], _ptr(Q), stride[2], _ptr(AP), stride[3],
                            _ptr(X0), _ptr(seeds), cref, _ptr(rtab), _ptr(outs.x), _ptr(outs.u), _ptr(outs.v),
                            _ptr(outs.r), _ptr(outs.z), _ptr(outs.y), _ptr(outs.status), _ptr(outs.t_fail),
                            _ptr(outs.u_peak), a, b)
        if failed:
            raise MemoryError(f"the C loop could not allocate its work vectors (samples {a} .. {b - 1})")

    on_threads(call, N, per_task)
    del keep


class Stepper:
    """The step API on a C build: :func:`.loop.observe_range` and :func:`.loop.advance_range` with the numba
    entries' arguments (the same bits), for an :class:`~robustctl.engine.stepping.OpenLoop`."""

    def __init__(self, cl: CLoop, cfg):
        self.cl = cl
        self._cfg, self._keep = cfg_struct(cfg, 1)
        self._cref = ctypes.byref(self._cfg)

    @staticmethod
    def _check(*arrays):
        for a in arrays:
            if not a.flags.c_contiguous:
                raise ValueError("the step API's arrays must be C-contiguous")

    def observe(self, P, X, V, seeds, steps, ybuf, Y, status, t_fail, a: int, b: int) -> None:
        self._check(X, V, seeds, steps, ybuf, Y, status, t_fail)
        assert status.dtype == np.int8 and seeds.dtype == np.uint64 and steps.dtype == np.int64
        self.cl.lib.rc_observe_range(_ptr(P), 0 if P.shape[0] == 1 else P.dtype.itemsize, _ptr(X), _ptr(V),
                                     _ptr(seeds), _ptr(steps), self._cref, _ptr(ybuf), _ptr(Y), _ptr(status),
                                     _ptr(t_fail), a, b)

    def advance(self, P, Q, AP, X, U, V, ULIM, UPREV, DN, seeds, steps, status, t_fail, a: int, b: int) -> None:
        self._check(X, U, V, ULIM, UPREV, DN, seeds, steps, status, t_fail)
        assert status.dtype == np.int8 and seeds.dtype == np.uint64 and steps.dtype == np.int64
        stride = [0 if r.shape[0] == 1 else r.dtype.itemsize for r in (P, Q, AP)]
        self.cl.lib.rc_advance_range(_ptr(P), stride[0], _ptr(Q), stride[1], _ptr(AP), stride[2], _ptr(X), _ptr(U),
                                     _ptr(V), _ptr(ULIM), _ptr(UPREV), _ptr(DN), _ptr(seeds), _ptr(steps),
                                     self._cref, _ptr(status), _ptr(t_fail), a, b)


def unavailable_warning(err: CUnavailable, kernel: str = "scalar") -> None:
    """Warn where the C build was asked for by name (``$ROBUSTCTL_CC``) and that compiler cannot build it (it
    does not run, or fails): the run goes on on the numba build, at numba's compile time. Translation
    refusals and an unset or ``none`` ROBUSTCTL_CC stay silent (``ROBUSTCTL_CLOOP_DEBUG=1`` prints every
    reason)."""
    env = os.environ.get("ROBUSTCTL_CC", "").strip()
    if env and env.lower() != "none" and not getattr(err, "translation", False):
        warnings.warn(f"ROBUSTCTL_CC={env!r}: {str(err).splitlines()[0]}; the {kernel} kernel runs its numba build",
                      RuntimeWarning, stacklevel=4)
