#!/usr/bin/env python3
"""Benchmark: the blocked kernel's noise generator in C (``blocked._lane_normals`` translated), alone: its own form (``rc_vlog_u01``,
``rc_vsincos_turn``) against the same generator with the general ``rc_vlog`` and ``rc_vsincos``, and
the hand-written yardstick's Box-Muller loop (``../shared/bench/rise_reference.c``'s, compiled as the
yardstick is, ``-O3 -march=native -ffast-math``), one thread, alternating in one process.

    python benchmarks/bench_noise.py [--periods 200000] [--rounds 5]

Each variant draws the four disturbance numbers of the Chapter 4 Monte Carlo (two Box-Muller pairs) for a
block of samples and a period, ``--periods`` times. Prints ns per sample and period of each round and the
medians, after checking that the two robustctl forms give the same bits. Ends with one JSON line.
"""
from __future__ import annotations

import argparse
import ctypes
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from robustctl.engine import cblocked

#: the yardstick's noise loop (rise_reference.c's sim_block, noise on), on its own: 64 samples per block
YARDSTICK = r"""
#include <math.h>
#include <stdint.h>
static inline uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static inline double u01(uint64_t h) { return ((double)(h >> 11) + 1.0) * (1.0 / 9007199254740992.0); }
#define BLK 64
double yardstick(long periods, uint64_t seed) {
    static double d[4][BLK];
    const double stdv[4] = {1.0, 0.5, 0.5, 0.5};
    double acc = 0.0;
    for (long k = 0; k < periods; k++) {
        #pragma omp simd
        for (int s = 0; s < BLK; s++) {
            uint64_t base = mix64(seed ^ mix64((uint64_t)s * 0x9E3779B97F4A7C15ULL + (uint64_t)k));
            double a = u01(mix64(base + 1)), bq = u01(mix64(base + 2));
            double a2 = u01(mix64(base + 5)), b2 = u01(mix64(base + 6));
            double rad = sqrt(-2.0 * log(a)), th = 6.283185307179586 * bq;
            double rad2 = sqrt(-2.0 * log(a2)), th2 = 6.283185307179586 * b2;
            d[0][s] = stdv[0] * rad * cos(th); d[1][s] = stdv[1] * rad * cos(th - 1.5707963267948966);
            d[2][s] = stdv[2] * rad2 * cos(th2); d[3][s] = stdv[3] * rad2 * cos(th2 - 1.5707963267948966);
        }
        acc += d[k & 3][k & 63];
    }
    return acc;
}
"""

_DRIVER = r"""
double draw_%(name)s(long periods, const uint64_t *seeds, double *out) {
    double acc = 0.0;
    for (long k = 0; k < periods; k++) {
        #pragma omp simd
        for (long long l = 0; l < RC_W; l++)
            rc_lane_normals_%(name)s(seeds[l], k, out, 4 * RC_W, 4, l);
        acc += out[k & 127];
    }
    return acc;
}
"""
_HEAD = "static inline __attribute__((always_inline)) void rc_lane_normals("


def _generator(name: str, general: bool) -> str:
    """The blocked kernel's noise generator as the kernel has it (``blocked._lane_normals`` translated), renamed;
    with ``general`` the general log and sine-cosine in place of its own. Called in a lane loop as the kernel
    calls it."""
    c = cblocked._translated()
    text = c[c.index(_HEAD):]
    text = text[:text.index("\n}\n") + 3].replace("rc_lane_normals(", f"rc_lane_normals_{name}(")
    if general:
        text = text.replace("rc_vlog_u01(", "rc_vlog(").replace("rc_vsincos_turn(", "rc_vsincos(")
    return text + _DRIVER % {"name": name}


def _build(folder: Path, name: str, text: str, flags) -> ctypes.CDLL:
    src, lib = folder / f"{name}.c", folder / f"{name}.so"
    src.write_text(text)
    subprocess.run([shutil.which("gcc"), *flags, "-fPIC", "-shared", "-o", str(lib), str(src), "-lm"], check=True)
    return ctypes.CDLL(str(lib))


def _cpu(fn, *args) -> float:
    import time
    t = time.thread_time()
    fn(*args)
    return time.thread_time() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--periods", type=int, default=200_000)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    if shutil.which("gcc") is None:
        print("no gcc: nothing to measure", file=sys.stderr)
        return 1
    import numpy as np
    W = cblocked.W
    flags = [f for f in cblocked.CFLAGS if f not in ("-fPIC", "-shared")]
    c = cblocked._translated()
    head = "#include <stdlib.h>\n#define RC_W %d\n" % W + c[:c.index(_HEAD)]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ours = _build(folder, "ours", head + _generator("own", False) + _generator("general", True), flags)
        yard = _build(folder, "yard", YARDSTICK, ["-O3", "-march=native", "-ffast-math", "-fopenmp"])
        dp, u64p = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_uint64)
        for f in (ours.draw_own, ours.draw_general):
            f.argtypes, f.restype = [ctypes.c_long, u64p, dp], ctypes.c_double
        yard.yardstick.argtypes, yard.yardstick.restype = [ctypes.c_long, ctypes.c_uint64], ctypes.c_double
        seeds = np.arange(1, W + 1, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)
        outs = {}
        for name in ("own", "general"):
            out = np.zeros(4 * W)
            getattr(ours, f"draw_{name}")(1000, seeds.ctypes.data_as(u64p), out.ctypes.data_as(dp))
            outs[name] = out
        same = bool(np.array_equal(outs["own"].view(np.int64), outs["general"].view(np.int64)))
        print(f"the two robustctl forms give the same bits: {same}")
        ns = {"own": [], "general": [], "yardstick": []}
        out = np.zeros(4 * W)
        for _ in range(a.rounds):
            for name in ("own", "general"):
                dt = _cpu(getattr(ours, f"draw_{name}"), a.periods, seeds.ctypes.data_as(u64p), out.ctypes.data_as(dp))
                ns[name].append(dt / (a.periods * W) * 1e9)
            ns["yardstick"].append(_cpu(yard.yardstick, a.periods, 7) / (a.periods * 64) * 1e9)
    med = {k: statistics.median(v) for k, v in ns.items()}
    for k, v in ns.items():
        print(f"{k:10s} ns per sample and period: {', '.join(f'{x:.2f}' for x in v)}  median {med[k]:.2f}")
    print(f"own form against the general functions: {med['general'] / med['own']:.3f} times as fast; "
          f"against the yardstick's noise: {med['yardstick'] / med['own']:.3f}")
    print(json.dumps({"same_bits": same, "ns_per_sample_period": ns, "median": med}))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
