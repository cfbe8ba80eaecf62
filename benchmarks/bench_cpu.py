"""Single-thread work per CPU second of the Chapter 4 Monte Carlo, and the CPU cost of a first compile.

    NUMBA_NUM_THREADS=1 python benchmarks/bench_cpu.py [N]      # prints one JSON line

The closed loop of benchmarks/bench_ch4.py (RISE, b ~ U(0.5, 1)^4, noise on, 30 s at 1 kHz). CPU seconds,
not wall time, so a busy neighbour moves the figure less: three rounds (each number, and the median),
``first_compile_cpu_s`` (a child process with an empty kernel cache) and ``cached_run_cpu_s`` (the same child
again; the child's compiler included). Run two installs back to back to compare them. The batch runs on the
kernel ``kernel="auto"`` gives (the scalar one); ``ROBUSTCTL_KERNEL=blocked`` measures the blocked kernel.
"""
import json, os, resource, subprocess, sys, tempfile, time
import numpy as np
N = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
import robustctl as rc
from robustctl.plants.quadrotor import Quadrotor
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory
b = np.random.default_rng(12345).uniform(0.5, 1.0, (N, 4))
plants = [Quadrotor(b=tuple(r)) for r in b]
kw = dict(t_final=30.0, Ts=1e-3, reference=quadrotor_trajectory(), record_every=10000, seed=12345,
          noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5)))
x0 = [0, 0.1, 0.1, 0.1, 0, 0, 0, 0]
rc.simulate(plants[:4], RiseQuadrotor(), x0, **{**kw, "t_final": 0.01, "record_every": 1})
rates = []
for _ in range(3):
    c = time.process_time()
    res = rc.simulate(plants, RiseQuadrotor(), x0, **kw)
    rates.append(N * 30000 / (time.process_time() - c))
from bench_compile import LIBRARY   # the same fresh-process run of a new pair (one definition of it)
SINGLE = LIBRARY.format(kernel="scalar")
def child_cpu(env):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-c", SINGLE], env=env, check=True, capture_output=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
with tempfile.TemporaryDirectory() as d:
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": d}
    first = child_cpu(env)
    warm = child_cpu(env)
print(json.dumps({"N": N, "Msteps_per_cpu_s": [round(r / 1e6, 3) for r in rates],
                  "median": round(sorted(rates)[1] / 1e6, 3), "first_compile_cpu_s": round(first, 2),
                  "cached_run_cpu_s": round(warm, 2), "e30": float(np.nanmean(np.linalg.norm(res.error()[:, -1, :4], axis=1)))}))
