#!/usr/bin/env python3
"""robustctl beside OpenSMC 2.0.0 (PyPI `opensmc`): same trajectories, and the speed on one batch.

    pip install opensmc==2.0.0
    PYTHONPATH=src python benchmarks/opensmc_compare.py [--n 50] [--n-batch 10000]

Double integrator (J = 1), x0 = [1, 0], Ts = 1 ms, 5 s, one RK4 step per period in both. Prints,
for the classical (Liu 2017 (1.4)), super-twisting and terminal laws, sup |x_OpenSMC - x_robustctl|
and sup |u_OpenSMC - u_robustctl| without disturbance and with d = 0.5 sin 2t (OpenSMC holds d
over each step, robustctl evaluates it at every RK stage: an O(Ts) difference). Then the time of
--n runs of super-twisting with per-sample gains k1 ~ U(2, 4): OpenSMC one run after another (it
has no batch), robustctl as one batch (after a warm-up call, so no compile time is counted), and
robustctl on --n-batch samples, as sample-steps per second.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import robustctl as rc
from robustctl.disturbances.sines import SumOfSines
from robustctl.plants.double_integrator import DoubleIntegrator

try:
    from opensmc.plants.double_integrator import DoubleIntegrator as OpenDI
    from opensmc.simulator import Simulator
except ImportError:                                       # pragma: no cover
    raise SystemExit("needs OpenSMC: pip install opensmc==2.0.0")

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_opensmc_peer import pair  # noqa: E402  (the law pairs, written once)

TS, T = 1e-3, 5.0


def compare():
    print(f"== trajectories (Ts = {TS:g} s, {T:g} s) ==")
    print(f"{'law':>15} {'disturbance':>12} {'sup|dx|':>10} {'sup|du|':>10}")
    for name in ("classical", "super-twisting", "terminal"):
        for d in (0.0, 0.5):
            peer, ours = pair(name, TS)
            dist = (lambda t, d=d: np.array([0.0, d * np.sin(2 * t)])) if d else None
            r = Simulator(dt=TS, T=T).run(peer, OpenDI(J=1.0), dist_fn=dist, x0=np.array([1.0, 0.0]))
            res = rc.simulate(DoubleIntegrator(), ours, [1.0, 0.0], t_final=T, Ts=TS,
                              disturbance=SumOfSines(amplitude=[[d]], omega=[[2.0]]) if d else None)
            print(f"{name:>15} {'none' if not d else '0.5 sin 2t':>12} {np.max(np.abs(r['x'] - res.x[0])):10.2e} "
                  f"{np.max(np.abs(r['u'][:-1] - res.u[0, :-1])):10.2e}")


def speed(n, n_batch):
    from opensmc.controllers.classical import ClassicalSMC
    from opensmc.reaching.super_twisting import SuperTwisting
    from robustctl.controllers.composed_smc import ComposedSMC
    k1 = np.random.default_rng(0).uniform(2.0, 4.0, max(n, n_batch))
    steps = int(round(T / TS))
    t0 = time.perf_counter()
    for i in range(n):
        Simulator(dt=TS, T=T).run(ClassicalSMC(c=2.0, reaching=SuperTwisting(k1=k1[i], k2=4.0, dt=TS)), OpenDI(J=1.0),
                                  x0=np.array([1.0, 0.0]))
    t_peer = time.perf_counter() - t0
    laws = [ComposedSMC(lam=2.0, reaching="super-twisting", k=k, k2=4.0) for k in k1]
    rc.simulate(DoubleIntegrator(), laws[:2], [1.0, 0.0], t_final=T, Ts=TS)          # warm-up: load the kernel
    t0 = time.perf_counter()
    rc.simulate(DoubleIntegrator(), laws[:n], [1.0, 0.0], t_final=T, Ts=TS)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    rc.simulate(DoubleIntegrator(), laws[:n_batch], [1.0, 0.0], t_final=T, Ts=TS, record_every=100)
    t_big = time.perf_counter() - t0
    print(f"\n== speed: super-twisting, {steps} periods per sample ==")
    print(f"OpenSMC   {n:6d} runs one by one: {t_peer:8.2f} s  {n * steps / t_peer:12.3g} sample-steps/s")
    print(f"robustctl {n:6d} samples, 1 batch : {t_ours:8.2f} s  {n * steps / t_ours:12.3g} sample-steps/s"
          f"  (ratio {t_peer / t_ours:.0f}x)")
    print(f"robustctl {n_batch:6d} samples, 1 batch : {t_big:8.2f} s  {n_batch * steps / t_big:12.3g} sample-steps/s"
          f"  (ratio per sample-step {(n_batch * steps / t_big) / (n * steps / t_peer):.0f}x)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--n-batch", type=int, default=10000)
    a = ap.parse_args()
    compare()
    speed(a.n, a.n_batch)
