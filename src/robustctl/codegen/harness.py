"""Compile generated C with gcc and replay recorded measurements through it (golden vectors, timing).

:func:`build` writes the generated files plus a small replay harness (not part of the generated
code) into a folder and compiles a shared library; :func:`replay` feeds it the measurements and
references of a recorded run and returns its controls; :func:`time_step` the mean time of one
step in nanoseconds measured inside C; :func:`parameter_layout` the C struct's size, the
``offsetof`` of every parameter and its compiled-in bytes (to compare with the record of
:meth:`~robustctl.component.Declared.pack`). Needs ``gcc`` on PATH.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np

from ..errors import RobustCtlError
from .c import generate, law_sizes, record_layout

HARNESS = """#define _POSIX_C_SOURCE 199309L
#include <stddef.h>
#include <string.h>
#include <time.h>
#include "{base}.h"
#define RC_NR_BUF ({P}_NR > 0 ? {P}_NR : 1)
long long rc_layout(long long *off) {{
{offsets}
    return (long long)sizeof({base}_params);
}}
const void *rc_parameters(void) {{ return {base}_parameters(); }}
void rc_replay(int n, const double *Y, const double *R, double *U, int fill) {{
    {base}_state s; {R} y[{P}_NY], r[RC_NR_BUF], u[{P}_NU]; int k, j;
    memset(r, 0, sizeof r);                         /* a law with no reference (NR 0) is handed zeros */
    if (fill >= 0) memset(&s, fill, sizeof s);      /* memory as a caller may leave it: not zeroed */
    for (k = 0; k < n; k++) {{
        for (j = 0; j < {P}_NY; j++) y[j] = ({R})Y[k * {P}_NY + j];
        for (j = 0; j < {P}_NR; j++) r[j] = ({R})R[k * {P}_NR + j];
        if (k == 0) {base}_init(&s, ({R})0, y, r);
        {base}_step(&s, ({R})(k * {P}_TS), y, r, u);
        for (j = 0; j < {P}_NU; j++) U[k * {P}_NU + j] = (double)u[j];
    }}
}}
double rc_time_step(int n, int reps, const double *Y, const double *R) {{
    {base}_state s; {R} y[{P}_NY], r[RC_NR_BUF], u[{P}_NU]; int k, j, q; struct timespec a, b; volatile {R} sink = 0;
    memset(r, 0, sizeof r);
    for (j = 0; j < {P}_NY; j++) y[j] = ({R})Y[j];
    for (j = 0; j < {P}_NR; j++) r[j] = ({R})R[j];
    {base}_init(&s, ({R})0, y, r);
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (q = 0; q < reps; q++) for (k = 0; k < n; k++) {{
        for (j = 0; j < {P}_NY; j++) y[j] = ({R})Y[k * {P}_NY + j];
        {base}_step(&s, ({R})(k * {P}_TS), y, r, u);
        sink += u[0];
    }}
    clock_gettime(CLOCK_MONOTONIC, &b);
    return ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / ((double)n * reps);
}}
"""


class Built:
    """A compiled generated law (what :func:`build` returns): the library and its sizes.

    ``replay`` and ``time_step`` call it; ``leaves`` maps each parameter scalar to its C member.
    """

    def __init__(self, lib, folder: Path, base: str, nu: int, ny: int, nr: int, object_bytes: int, text_bytes: int,
                 leaves=()):
        self.lib, self.folder, self.base = lib, folder, base
        self.nu, self.ny, self.nr = nu, ny, nr
        self.object_bytes, self.text_bytes = object_bytes, text_bytes
        self.leaves = list(leaves)          # (C member designator, record offset, size) per parameter scalar


def build(controller, folder, *, Ts: float, ny: int | None = None, nr: int | None = None,
          precision: str = "float64", name: str = "law", cflags=("-O2",)) -> Built:
    """Generate, compile and load ``controller`` (sizes from the controller; ``ny``/``nr`` as in
    :func:`~robustctl.codegen.c.generate`)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        raise RobustCtlError("gcc not found on PATH. Fix: install gcc to compile generated code")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    h, c = generate(controller, Ts=Ts, ny=ny, nr=nr, precision=precision, name=name)
    _, _, ny, nr = law_sizes(controller, ny, nr)
    (folder / f"{name}.h").write_text(h)
    (folder / f"{name}.c").write_text(c)
    R = "double" if precision == "float64" else "float"
    leaves = record_layout(controller, name)
    offsets = "\n".join(f"    off[{i}] = (long long)offsetof({name}_params, {d});"
                        for i, (d, _, _) in enumerate(leaves))
    (folder / "harness.c").write_text(HARNESS.format(base=name, P=name.upper(), R=R, offsets=offsets))
    obj = folder / f"{name}.o"
    for args in ([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", *cflags, "-fPIC", "-c", str(folder / f"{name}.c"),
                  "-o", str(obj)],
                 [gcc, "-std=c99", *cflags, "-fPIC", "-shared", str(folder / "harness.c"), str(obj), "-lm",
                  "-o", str(folder / "lib.so")]):
        r = subprocess.run(args, capture_output=True, text=True)
        if r.returncode:
            raise RobustCtlError(f"gcc failed on the generated code:\n{r.stderr[:4000]}")
    size = subprocess.run(["size", str(obj)], capture_output=True, text=True)
    text = int(size.stdout.splitlines()[1].split()[0]) if size.returncode == 0 else -1
    lib = ctypes.CDLL(str(folder / "lib.so"))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.rc_replay.argtypes = [ctypes.c_int, dp, dp, dp, ctypes.c_int]
    lib.rc_time_step.argtypes = [ctypes.c_int, ctypes.c_int, dp, dp]
    lib.rc_time_step.restype = ctypes.c_double
    lib.rc_layout.argtypes = [ctypes.POINTER(ctypes.c_longlong)]
    lib.rc_layout.restype = ctypes.c_longlong
    lib.rc_parameters.restype = ctypes.c_void_p
    return Built(lib, folder, name, controller.nu, ny, nr, obj.stat().st_size, text, leaves)


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def _inputs(b: Built, Y, R):
    Y = np.ascontiguousarray(Y, dtype=float).reshape(-1, b.ny)
    R = np.ascontiguousarray(R, dtype=float).reshape(Y.shape[0], -1)
    if R.shape[1] != b.nr:
        raise RobustCtlError(f"references have {R.shape[1]} columns, the generated law reads NR = {b.nr}")
    if R.shape[1] == 0:
        R = np.zeros((Y.shape[0], 1))
    return Y, np.ascontiguousarray(R)


def parameter_layout(b: Built):
    """(sizeof the C parameter struct, [offsetof each parameter scalar], its compiled-in bytes)."""
    off = (ctypes.c_longlong * max(len(b.leaves), 1))()
    size = int(b.lib.rc_layout(off))
    data = ctypes.string_at(b.lib.rc_parameters(), size)
    return size, [int(off[i]) for i in range(len(b.leaves))], data


def replay(b: Built, Y, R, state_fill: int | None = None) -> np.ndarray:
    """Controls of the compiled law for measurements Y (n, ny) and references R (n, nr); ``state_fill``: a
    byte (0 .. 255) every byte of the state struct holds before ``_init`` (0xFF: NaN), as memory a caller
    did not zero (default: the stack as it is)."""
    Y, R = _inputs(b, Y, R)
    U = np.zeros((Y.shape[0], b.nu))
    fill = -1 if state_fill is None else int(state_fill)
    if not -1 <= fill <= 255:
        raise RobustCtlError(f"state_fill = {state_fill} is not a byte. Fix: give 0 .. 255 or None")
    b.lib.rc_replay(Y.shape[0], _ptr(Y), _ptr(R), _ptr(U), fill)
    return U


def time_step(b: Built, Y, R, reps: int = 20) -> float:
    """Mean ns per step inside C over ``reps`` passes of the recorded measurements."""
    Y, R = _inputs(b, Y, R)
    return float(b.lib.rc_time_step(Y.shape[0], int(reps), _ptr(Y), _ptr(R)))
