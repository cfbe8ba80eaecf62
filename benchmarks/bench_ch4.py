#!/usr/bin/env python3
"""Benchmark: the Chapter 4 RISE quadrotor Monte Carlo through robustctl's public API, beside the
hand-written C reference of ../shared/bench (run back to back, in the same invocation).

    python benchmarks/bench_ch4.py [--n 2000] [--noise 1] [--kernel blocked] [--rounds 3] [--scaling]

Figures, in this order (a shared machine moves wall-clock ratios; CPU seconds of one thread hold):

1. single thread, work per CPU second: the reference with OMP_NUM_THREADS=1 (its
   ``sample_steps_per_cpu_s``) and robustctl in a child process with NUMBA_NUM_THREADS=1
   (``time.process_time``), ``--rounds`` rounds each, alternating; min and median of the ratio;
2. the wall-clock ratio with every thread (the reference's OpenMP default and numba's pool);
3. ``cold_single_run_s``: a fresh process (imports, kernel loaded from the on-disk cache, one
   deterministic 30 s run) with that kernel already cached; ``first_compile_s``: the same with an
   empty cache (imports + compilation + run); both wall clock, and ``..._cpu_s`` the process's CPU
   seconds (the figure that holds on a shared machine: the wall clock moved 19 -> 25 s in one hour);
4. with ``--scaling``: CPU seconds per sample-step against N (1 .. 1e5, 1 s horizon), against the
   horizon (N = 1000) and against the number of states (a chain of integrators under state feedback).

The closed loop is the one of shared/bench/README.md: b ~ U(0.5, 1)^4 (seed 12345), RISE gains of
Section 4.5, 1 ms periods, one RK4 step per period, 30 s, Gaussian disturbance with std
[1, .5, .5, .5] held per period, e1 at 10/20/30 s and max |u_j| kept. Ends with one JSON line.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REFERENCE = HERE.parent.parent / "shared" / "bench" / "reference.py"

SETUP = """
import time, numpy as np, robustctl as rc
from robustctl.plants.quadrotor import Quadrotor
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory
X0 = [0, .1, .1, .1, 0, 0, 0, 0]
"""
SINGLE = SETUP + """
r = rc.simulate(Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), RiseQuadrotor(), X0, t_final=30.0, Ts=1e-3,
                reference=quadrotor_trajectory(), record_every=10000, kernel={kernel!r})
print(time.perf_counter() - T0, time.process_time(), float(np.linalg.norm(r.error()[0, -1, :4])), float(r.u_peak[0, 0]))
"""
BATCH = SETUP + """
import json, sys
n, noise, kernel, t_final = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], float(sys.argv[4])
b = np.random.default_rng(12345).uniform(0.5, 1.0, (n, 4))
plants = [Quadrotor(b=tuple(row)) for row in b]
kw = dict(t_final=t_final, Ts=1e-3, reference=quadrotor_trajectory(), record_every=int(round(t_final * 1000)) // 3 or 1,
          seed=12345, kernel=kernel, noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5) if noise else 0.0))
rc.simulate(plants[:70], RiseQuadrotor(), X0, **{**kw, "t_final": 0.01, "record_every": 1})    # load the kernels
c, w = time.process_time(), time.perf_counter()
res = rc.simulate(plants, RiseQuadrotor(), X0, **kw)
print(json.dumps({"cpu_s": time.process_time() - c, "wall_s": time.perf_counter() - w, "ok": int(res.ok.sum()),
                  "steps": n * int(round(t_final * 1000))}))
"""
STATES = """
import sys, time, json, numpy as np, robustctl as rc
from robustctl.plants.linear import LinearPlant
from robustctl.controllers.state_feedback import StateFeedback
nx, n, kernel = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
A = np.diag(np.ones(nx - 1), 1); B = np.zeros((nx, 1)); B[-1, 0] = 1.0
K = np.ones((1, nx))
kw = dict(t_final=1.0, Ts=1e-3, record_every=1000, kernel=kernel, noise=rc.GaussianNoise(std=0.1))
p, law = LinearPlant(A=A, B=B), StateFeedback(K=K)
rc.simulate(p, law, np.zeros(nx), **{**kw, "t_final": 0.01, "record_every": 1}, seeds=np.arange(70))
c = time.process_time()
rc.simulate(p, law, np.full(nx, 0.1), seeds=np.arange(n), **kw)
print(json.dumps({"cpu_s": time.process_time() - c, "steps": n * 1000}))
"""


def child(code: str, *args, env=None) -> str:
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                         env=env or os.environ, check=True)
    return out.stdout.strip().splitlines()[-1]


def reference(n: int, noise: int, threads: int | None) -> dict | None:
    if not REFERENCE.exists():
        return None
    env = dict(os.environ)
    if threads:
        env["OMP_NUM_THREADS"] = str(threads)
    out = subprocess.run([sys.executable, str(REFERENCE), "--n", str(n), "--noise", str(noise)],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def ours(n: int, noise: int, kernel: str, threads: int | None, t_final: float = 30.0) -> dict:
    env = dict(os.environ)
    if threads:
        env["NUMBA_NUM_THREADS"] = str(threads)
    return json.loads(child(BATCH, n, noise, kernel, t_final, env=env))


def fresh_single(kernel: str, env) -> tuple[float, float, float, float]:
    """(wall s, CPU s, |e1(30)|, max |u1|) of the single run in a fresh process."""
    code = "import time; T0 = time.perf_counter()\n" + SINGLE.format(kernel=kernel)
    t, c, e, u = map(float, child(code, env=env).split())
    return t, c, e, u


def scaling(kernel: str) -> dict:
    table = {"N (1 s horizon)": {}, "horizon s (N = 1000)": {}, "states (N = 1000, 1 s)": {}}
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    for n in (1, 10, 100, 1000, 10_000, 100_000):
        r = json.loads(child(BATCH, n, 1, kernel, 1.0, env=env))
        table["N (1 s horizon)"][n] = round(r["cpu_s"] / r["steps"] * 1e9, 1)
    for tf in (1.0, 3.0, 10.0, 30.0):
        r = json.loads(child(BATCH, 1000, 1, kernel, tf, env=env))
        table["horizon s (N = 1000)"][tf] = round(r["cpu_s"] / r["steps"] * 1e9, 1)
    for nx in (2, 4, 8, 16):
        r = json.loads(child(STATES, nx, 1000, kernel, env=env))
        table["states (N = 1000, 1 s)"][nx] = round(r["cpu_s"] / r["steps"] * 1e9, 1)
    print("CPU ns per sample-step, one thread (" + kernel + " kernel):")
    for what, row in table.items():
        print(f"  {what:24s} " + "  ".join(f"{k}: {v}" for k, v in row.items()))
    return table


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--noise", type=int, default=1)
    ap.add_argument("--kernel", default="blocked", choices=("scalar", "blocked"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--skip-wall", action="store_true", help="skip the all-threads wall-clock comparison")
    ap.add_argument("--scaling", action="store_true", help="also print the scaling table")
    a = ap.parse_args()

    ratios, ref_rates, our_rates = [], [], []
    for _ in range(a.rounds):                      # alternate: both sides see the same load
        ref = reference(a.n, a.noise, 1)
        mine = ours(a.n, a.noise, a.kernel, 1)
        rate = mine["steps"] / mine["cpu_s"]
        our_rates.append(rate)
        if ref:
            ref_rates.append(ref["sample_steps_per_cpu_s"])
            ratios.append(rate / ref["sample_steps_per_cpu_s"])
        print(f"single thread: robustctl ({a.kernel}) {rate / 1e6:.2f} M sample-steps per CPU s"
              + (f", reference {ref['sample_steps_per_cpu_s'] / 1e6:.2f} M, ratio {ratios[-1]:.3f}" if ref else ""))
    wall = None
    if not a.skip_wall:
        ref = reference(a.n, a.noise, None)
        mine = ours(a.n, a.noise, a.kernel, None)
        if ref:
            wall = (mine["steps"] / mine["wall_s"]) / ref["sample_steps_per_s"]
            print(f"all threads, wall clock: robustctl {mine['steps'] / mine['wall_s'] / 1e6:.2f} M/s, "
                  f"reference {ref['sample_steps_per_s'] / 1e6:.2f} M/s, ratio {wall:.3f}")
    env = dict(os.environ)
    fresh_single(a.kernel, env)                    # make sure the single-sample kernel is cached
    cold, cold_cpu, e_nom, u_nom = fresh_single(a.kernel, env)
    with tempfile.TemporaryDirectory() as d:
        first, first_cpu, _, _ = fresh_single(a.kernel, {**env, "ROBUSTCTL_CACHE_DIR": d})
    print(f"single deterministic 30 s run in a fresh process: {cold:.2f} s, {cold_cpu:.2f} CPU s (kernel cached); "
          f"{first:.2f} s, {first_cpu:.2f} CPU s (empty cache, includes compilation); |e1(30)| {e_nom:.4g}, "
          f"max|u1| {u_nom:.2f} N")
    table = scaling(a.kernel) if a.scaling else None
    med = statistics.median
    print(json.dumps({
        "kernel": a.kernel, "N": a.n, "noise": a.noise, "rounds": a.rounds,
        "sample_steps_per_cpu_s": [round(r) for r in our_rates],
        "reference_sample_steps_per_cpu_s": [round(r) for r in ref_rates] or None,
        "ratio_min": round(min(ratios), 4) if ratios else None,
        "ratio_median": round(med(ratios), 4) if ratios else None,
        "two_thread_wall_ratio": round(wall, 4) if wall is not None else None,
        "cold_single_run_s": round(cold, 3), "first_compile_s": round(first, 3),
        "cold_single_run_cpu_s": round(cold_cpu, 3), "first_compile_cpu_s": round(first_cpu, 3),
        "e1_30_nominal": e_nom, "umax1_nominal": u_nom, "scaling_ns_per_step": table}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
