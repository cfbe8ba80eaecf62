#!/usr/bin/env python3
"""Benchmark: the Chapter 4 RISE quadrotor Monte Carlo through robustctl's public API,
beside the hand-written C reference of ../shared/bench (run first, in the same process run).

Prints the reference's JSON line, the project's figure, the ratio, and ends with one JSON line:
  {"sample_steps_per_s", "reference_sample_steps_per_s", "ratio", "cold_single_run_s", ...}

    python benchmarks/bench_ch4.py [--n 10000] [--noise 1] [--reps 2]

The closed loop is the one of shared/bench/README.md: b ~ U(0.5, 1)^4 (seed 12345), RISE
gains of Section 4.5, 1 ms periods, one RK4 step per period, 30 s, Gaussian disturbance
with std [1, .5, .5, .5] held per period, e1 at 10/20/30 s and max |u_j| kept.
"cold_single_run_s" is a fresh Python process (imports + kernel load from numba's
on-disk cache + one deterministic 30 s run); "first_compile_s" is the same with an empty cache.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REFERENCE = HERE.parent.parent / "shared" / "bench" / "reference.py"

SINGLE = """
import time; t0 = time.perf_counter()
import robustctl as rc
from robustctl.plants.quadrotor import Quadrotor
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory
r = rc.simulate(Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), RiseQuadrotor(), [0, .1, .1, .1, 0, 0, 0, 0], t_final=30.0,
                Ts=1e-3, reference=quadrotor_trajectory(), record_every=10000)
import numpy as np
print(time.perf_counter() - t0, float(np.linalg.norm(r.error()[0, -1, :4])), float(r.u_peak[0, 0]))
"""


def fresh_single(env) -> tuple[float, float, float]:
    out = subprocess.run([sys.executable, "-c", SINGLE], capture_output=True, text=True, env=env, check=True)
    t, e, u = map(float, out.stdout.split())
    return t, e, u


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--noise", type=int, default=1)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--skip-reference", action="store_true")
    a = ap.parse_args()

    ref = None
    if not a.skip_reference and REFERENCE.exists():
        out = subprocess.run([sys.executable, str(REFERENCE), "--n", str(a.n), "--noise", str(a.noise)],
                             capture_output=True, text=True, check=True)
        ref = json.loads(out.stdout.strip().splitlines()[-1])
        print("reference:", json.dumps(ref))

    import robustctl as rc
    from robustctl.controllers.rise_quadrotor import RiseQuadrotor
    from robustctl.plants.quadrotor import Quadrotor
    from robustctl.references.ramp_sine import quadrotor_trajectory

    b = np.random.default_rng(12345).uniform(0.5, 1.0, (a.n, 4))
    plants = [Quadrotor(b=tuple(r)) for r in b]
    kw = dict(t_final=30.0, Ts=1e-3, reference=quadrotor_trajectory(), record_every=10000, seed=12345)
    if a.noise:
        kw["noise"] = rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5))
    x0 = [0, 0.1, 0.1, 0.1, 0, 0, 0, 0]
    rc.simulate(plants[:4], RiseQuadrotor(), x0, **{**kw, "t_final": 0.01, "record_every": 1})  # load kernel
    best = np.inf
    for _ in range(a.reps):
        t = time.perf_counter()
        res = rc.simulate(plants, RiseQuadrotor(), x0, **kw)
        best = min(best, time.perf_counter() - t)
    sps = a.n * 30000 / best
    e30 = np.linalg.norm(res.error()[:, -1, :4], axis=1)
    print(f"robustctl: N={a.n} noise={a.noise}: {best:.3f} s, {sps / 1e6:.2f} M sample-steps/s; "
          f"ok {int(res.ok.sum())}/{a.n}; mean |e1(30)| {np.nanmean(e30):.3g}, worst max|u1| {np.nanmax(res.u_peak[:, 0]):.1f} N")

    env = dict(os.environ)
    cold, e_nom, u_nom = fresh_single(env)
    with tempfile.TemporaryDirectory() as d:
        first, _, _ = fresh_single({**env, "ROBUSTCTL_CACHE_DIR": d})
    print(f"single deterministic 30 s run in a fresh process: {cold:.2f} s (cached kernel), "
          f"{first:.2f} s (empty cache, includes compilation); |e1(30)| {e_nom:.4g}, max|u1| {u_nom:.2f} N")
    rsps = ref["sample_steps_per_s"] if ref else None
    print(json.dumps({"sample_steps_per_s": round(sps), "reference_sample_steps_per_s": rsps,
                      "ratio": round(sps / rsps, 4) if rsps else None, "cold_single_run_s": round(cold, 3),
                      "first_compile_s": round(first, 3), "N": a.n, "noise": a.noise,
                      "e1_30_nominal": e_nom, "umax1_nominal": u_nom}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
